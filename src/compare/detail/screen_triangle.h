// The exact (double precision) screen-space picture of one scene triangle that
// the mismatch classes are defined on: its polygon after the near/far clip,
// its view-space plane (for the exact depth at any sample) and the screen
// gradient of its window depth.
#pragma once

#include <cstdint>
#include <glm/glm.hpp>
#include <unordered_map>
#include <vector>

#include "core/core.h"
#include "scene/scene.h"

namespace tessera::compare::detail {

struct ScreenTriangle {
  /// Screen positions (pixels, y down) of the triangle clipped to
  /// near <= w <= far; empty when nothing with area remains.
  std::vector<glm::dvec2> polygon;
  /// View-space plane: dot(normal, p) = offset for the unclipped triangle.
  glm::dvec3 normal{0.0};
  double offset = 0.0;
  /// |∇d|: window depth change per pixel of screen motion (d is affine in
  /// screen space); infinite for a plane through the eye (seen edge-on).
  double depth_gradient = 0.0;
  /// Largest distance between two points of `polygon` (pixels).
  double diameter = 0.0;
};

/// Builds and caches ScreenTriangles of one scene, camera and image size.
/// Mismatches cluster along edges, so the same triangles recur.
class TriangleCache {
 public:
  TriangleCache(const scene::Scene& scene, DepthFormat format);
  /// The triangle `prim` of instance `mesh`; ids must be valid.
  const ScreenTriangle& Get(std::uint32_t mesh, std::uint32_t prim);
  /// Exact window depth where the view ray through screen position `s` meets
  /// the triangle's plane; NaN when the ray is parallel to it or meets it
  /// behind the eye.
  double WindowDepthAt(const ScreenTriangle& triangle, glm::dvec2 s) const;

 private:
  ScreenTriangle Build(std::uint32_t mesh, std::uint32_t prim) const;

  const scene::Scene& scene_;
  DepthFormat format_;
  glm::dmat4 view_;
  glm::dmat4 projection_;
  scene::ViewRays rays_;
  std::unordered_map<std::uint64_t, ScreenTriangle> cache_;
};

/// Euclidean distance from `p` to the nearest edge segment of the closed
/// polygon (to its points for fewer than three); infinity when empty.
double DistanceToBoundary(const std::vector<glm::dvec2>& polygon, glm::dvec2 p);
/// True when `p` is inside or on the convex polygon (either winding).
bool InsideConvex(const std::vector<glm::dvec2>& polygon, glm::dvec2 p);

}  // namespace tessera::compare::detail
