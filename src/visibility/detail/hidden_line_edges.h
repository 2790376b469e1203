// Edge extraction of hidden-line removal: meshes are welded by exact vertex
// position, faces meeting along each welded edge are found by sorting, and
// an edge is kept when it is a silhouette, a boundary or a crease
// (visibility.h's EdgeKind). Positions are the z-buffer's: clip space by the
// same transform arithmetic, view space for facing and dihedral angles.
#pragma once

#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "core/core.h"
#include "scene/scene.h"
#include "visibility/visibility.h"

namespace tessera::visibility::detail {

/// One edge to draw, with its end points in clip space (the z-buffer's
/// vertex-stage values, so that snapping reproduces its screen vertices).
struct DrawnEdge {
  glm::dvec4 clip_p{0.0}, clip_q{0.0};
  std::uint32_t mesh = 0;
  std::uint32_t prim = 0;             ///< the face it is drawn with (front if any)
  std::uint32_t other_prim = kNoHit;  ///< the second face of a two-face edge
  int slot_p = 0, slot_q = 1;         ///< vertex slots of p and q in face `prim`
  EdgeKind kind = EdgeKind::kBoundary;
  std::uint32_t first_face = 0, num_faces = 0;  ///< every face on it, in EdgeSet::faces
};

struct EdgeSet {
  std::vector<DrawnEdge> edges;
  std::vector<std::uint32_t> faces;  ///< prims of the faces along each edge
  std::int64_t silhouette = 0, boundary = 0, crease = 0;
};

/// The drawn edges of every instance. Indices must be valid (SetupFrame has
/// checked them). `view_projection` is the frame's clip from world matrix.
/// Triangles with a repeated welded vertex or zero area have no edges.
EdgeSet ExtractEdges(const scene::Scene& scene, const glm::dmat4& view,
                     const glm::dmat4& view_projection, FrontFace front_face);

/// The row order of the z-buffer's vertex stage, so clip positions agree bit for bit.
inline glm::dvec4 TransformPoint(const glm::dmat4& m, double x, double y, double z) {
  const auto row = [&](int r) { return (m[0][r] * x + m[1][r] * y) + (m[2][r] * z + m[3][r]); };
  return glm::dvec4(row(0), row(1), row(2), row(3));
}

}  // namespace tessera::visibility::detail
