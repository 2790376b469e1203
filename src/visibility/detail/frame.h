// The screen side of the object-space methods: each triangle of the scene is
// transformed, clipped (near/far, guard band), fanned and snapped exactly as
// the z-buffer does it (docs/verification.md), so that a sample is covered by
// the same triangles with the same depth and barycentrics. The methods decide
// only the order in which these are painted, and may cut a triangle into
// pieces; a piece covers the samples of its triangle on its side of the
// cutting planes (Constraint), so pieces partition their triangle's samples.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/core.h"
#include "scene/scene.h"

namespace tessera::visibility::detail {

/// A plane n·p = c in view space (eye at the origin, looking down -z).
struct Plane {
  glm::dvec3 n{0.0};
  double c = 0.0;
  double Side(const glm::dvec3& p) const { return glm::dot(n, p) - c; }
};

/// A fixed-point half-space E(p) + bias >= 0, E(p) = dx·(py - y0) - dy·(px - x0),
/// with the top-left bias (0 on top/left edges, -1 otherwise).
struct Edge {
  std::int64_t x0 = 0, y0 = 0, dx = 0, dy = 0, bias = 0;
  std::int64_t Evaluate(std::int64_t px, std::int64_t py) const {
    return dx * (py - y0) - dy * (px - x0);
  }
};

/// One snapped triangle as the z-buffer rasterizes it: a fan piece of a
/// triangle's clipped polygon, vertices in positive order.
struct ScreenTriangle {
  std::array<Edge, 3> edges;                 ///< edge k opposite vertex k
  std::array<std::int64_t, 3> vx{}, vy{};    ///< snapped vertices (fixed point)
  int px_min = 0, px_max = -1, py_min = 0, py_max = -1;  ///< clamped pixel box
  double x0 = 0, y0 = 0, d0 = 0, ddx = 0, ddy = 0;       ///< window-depth plane
  std::array<double, 3> inv_w{};
  std::array<glm::dvec3, 3> bary{};          ///< barycentrics in the source triangle
  std::array<glm::dvec3, 3> view{};          ///< view-space vertices (unsnapped)
  std::uint32_t source = 0;                  ///< index into Frame::sources
  /// The fast contract's terms, as the z-buffer's setup makes them: the
  /// depth plane at the snapped vertices in fp32 (z0, z1 - z0, z2 - z0) and
  /// the doubled snapped area; `fast` when the frame's contract is fast and
  /// the terms are finite (else the sample takes the plane in double).
  float z0 = 0.0f, dz1 = 0.0f, dz2 = 0.0f, twice_area = 1.0f;
  bool fast = false;
};

/// A scene triangle that has at least one ScreenTriangle.
struct SourceTriangle {
  std::uint32_t mesh = 0, prim = 0;
  std::array<glm::dvec3, 3> view{};     ///< view-space vertices
  Plane plane;                           ///< its view-space plane (unnormalized)
  std::uint32_t first_screen = 0, num_screen = 0;  ///< range in Frame::screen
};

/// One cutting plane a piece lies on the positive (s >= 0) or negative side
/// of; parent links to the next constraint of the same piece (-1: none), so
/// pieces share their ancestors' constraints.
struct Constraint {
  Plane plane;
  bool positive = true;
  std::int32_t parent = -1;
};

/// Everything the methods need of one frame, in submission order.
struct Frame {
  std::vector<SourceTriangle> sources;
  std::vector<ScreenTriangle> screen;
  glm::dmat4 view{1.0};  ///< view from world
  int width = 0, height = 0, subpixel_bits = 8;
  double tan_x = 0.0, tan_y = 0.0;  ///< view-ray slopes at the screen border
  DepthFormat format = DepthFormat::kF32Reversed;
  Precision precision = Precision::kExact;       ///< ContractOf the frame's options
  std::vector<std::int64_t> sample_x, sample_y;  ///< pattern offsets, fixed point
};

/// Validates the options and scene (Error naming `where` on failure: image
/// size against the fixed-point range, sub-pixel bits, pattern, camera,
/// indices, non-finite vertices) and sets up every triangle. Counts
/// triangles.input, triangles.culled.{frustum,backface,zero_area} and
/// triangles.rasterized (those with a ScreenTriangle) in stats.
Frame SetupFrame(const scene::Scene& scene, const RenderOptions& options,
                 const SamplePattern& pattern, Stats& stats);

/// Resets `out` to the frame's size, pattern and format (Error if it does
/// not fit in memory).
void ResetBuffer(const scene::Scene& scene, const Frame& frame, const SamplePattern& pattern,
                 VisibilityBuffer& out);

/// Paints the samples of screen triangle `t` that lie on the sides of the
/// constraint chain starting at `constraint` (-1: all of them), without a
/// depth test (the painter's overwrite). Returns the samples written.
std::int64_t PaintPiece(const Frame& frame, const ScreenTriangle& t,
                        const std::vector<Constraint>& constraints, std::int32_t constraint,
                        VisibilityBuffer& out);

/// Where the view ray through screen position (x, y) (pixels) meets `plane`
/// (not finite for a ray parallel to it).
glm::dvec3 PointOnPlane(const Frame& frame, const Plane& plane, double x, double y);

/// Whether the piece of `t` on the sides of the constraint chain starting at
/// `constraint` (-1: all of t) covers the sample at fixed-point (sx, sy):
/// the test PaintPiece applies to every sample.
bool CoversSample(const Frame& frame, const ScreenTriangle& t,
                  const std::vector<Constraint>& constraints, std::int32_t constraint,
                  std::int64_t sx, std::int64_t sy);

/// Pixels [x0, x1] x [y0, y1], inclusive.
struct PixelBox {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
};

/// Paints the samples of `t` inside `box` that pass the z-buffer's depth
/// test against `out` (strictly closer; ties keep what is there, so painting
/// in submission order reproduces the z-buffer exactly). Returns the samples
/// written.
std::int64_t PaintDepthTested(const Frame& frame, const ScreenTriangle& t, const PixelBox& box,
                              VisibilityBuffer& out);

}  // namespace tessera::visibility::detail
