// geometry: clipping. The foundation needs homogeneous Sutherland-Hodgman
// (the rasterizer's near/far/guard-band clip); the lecture's 2D algorithms
// (Cohen-Sutherland, Liang-Barsky, Nicholl-Lee-Nicholl, 2D Sutherland-Hodgman,
// Weiler-Atherton) are in the second public header geometry/clip2d.h.
#pragma once

#include <span>
#include <vector>

#include <glm/glm.hpp>

namespace tessera::geometry {

/// A polygon vertex in homogeneous clip space, with its barycentric
/// coordinates relative to the triangle it was cut from (so clipped pieces
/// can report attributes of the original triangle).
struct ClipVertex {
  glm::dvec4 position;   ///< clip space (x, y, z, w)
  glm::dvec3 bary;       ///< weights of the original triangle's vertices
};

/// A clip half-space: a point p is inside when dot(normal, p) + offset >= 0.
/// offset = 0 gives the homogeneous planes (x <= w, ...); a non-zero offset
/// gives planes such as the near plane w >= n that are affine in clip space.
/// Both are affine along a clip-space segment, which is all Sutherland-Hodgman
/// needs. Converts implicitly from a dvec4 (a homogeneous plane).
struct ClipPlane {
  glm::dvec4 normal{0.0};
  double offset = 0.0;

  ClipPlane() = default;
  ClipPlane(const glm::dvec4& plane_normal, double plane_offset = 0.0)  // NOLINT: implicit
      : normal(plane_normal), offset(plane_offset) {}
  /// Signed distance (scaled by |normal|) of a clip-space point.
  double Distance(const glm::dvec4& p) const;
};

/// Sutherland-Hodgman: clips the convex polygon `in` against one plane into
/// `out` (cleared first). A vertex exactly on the plane is inside and is
/// kept once; intersections are computed from the inside vertex towards the
/// outside one so that shared edges of two triangles clip to the same point.
void ClipPolygonToPlane(std::span<const ClipVertex> in, const ClipPlane& plane,
                        std::vector<ClipVertex>& out);

/// Clips `polygon` in place against every plane in turn; `scratch` is reused
/// storage. Returns false when nothing with area can remain (fewer than three
/// vertices), in which case `polygon` is left empty.
bool ClipPolygon(std::vector<ClipVertex>& polygon, std::span<const ClipPlane> planes,
                 std::vector<ClipVertex>& scratch);

}  // namespace tessera::geometry
