// geometry/clip2d: the lecture's 2D clipping catalogue (Computação Gráfica, "Recorte").
// Segments against an axis-aligned window (Cohen-Sutherland, Liang-Barsky,
// Nicholl-Lee-Nicholl), polygons against a convex polygon (Sutherland-Hodgman, with
// and without ghost edges) and any polygon against any polygon (Weiler-Atherton set
// operations). Inputs are validated here and bad ones throw tessera::Error.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <glm/glm.hpp>

namespace tessera::geometry {

/// Closed axis-aligned window [x_min, x_max] x [y_min, y_max].
struct Window {
  double x_min = 0.0, y_min = 0.0, x_max = 1.0, y_max = 1.0;
};

/// Result of clipping one segment. Semantics of all three algorithms: the closed
/// segment meets the closed window -> visible, and [p0, p1] is the part inside
/// (a single point, p0 == p1, when it only touches). p0 is the end nearer the input a.
struct SegmentClip {
  bool visible = false;
  glm::dvec2 p0{0.0}, p1{0.0};
};

/// What a segment clipper did, for the benchmarks' accept/reject rates.
struct SegmentStats {
  std::int64_t trivial_accept = 0;  ///< decided without any intersection
  std::int64_t trivial_reject = 0;  ///< decided without any intersection
  std::int64_t intersections = 0;   ///< intersection points computed
};

/// Throws tessera::Error unless the window is finite with x_min <= x_max, y_min <= y_max.
void ValidateWindow(const Window& window);

// The segment clippers take finite endpoints (validate at the edge with ValidateSegment).
SegmentClip ClipCohenSutherland(glm::dvec2 a, glm::dvec2 b, const Window& w,
                                SegmentStats* stats = nullptr);
SegmentClip ClipLiangBarsky(glm::dvec2 a, glm::dvec2 b, const Window& w,
                            SegmentStats* stats = nullptr);
SegmentClip ClipNichollLeeNicholl(glm::dvec2 a, glm::dvec2 b, const Window& w,
                                  SegmentStats* stats = nullptr);
/// Throws tessera::Error naming `where` when an endpoint is NaN or infinite.
void ValidateSegment(glm::dvec2 a, glm::dvec2 b, const char* where);

/// A ring: a closed polygon boundary, vertices in order, last joined to first.
using Ring = std::vector<glm::dvec2>;

/// Signed area of a ring (shoelace; positive when counter-clockwise).
double SignedArea(std::span<const glm::dvec2> ring);

/// Sutherland-Hodgman as the lecture gives it: `subject` clipped successively against
/// each half-plane of the convex `clip` polygon (either winding). A concave subject
/// that falls apart stays one ring joined by ghost edges along the clip boundary.
/// Throws tessera::Error when `clip` is not convex or has no area.
Ring ClipSutherlandHodgman(std::span<const glm::dvec2> subject,
                           std::span<const glm::dvec2> clip);

/// Sutherland-Hodgman with the lecture's ghost-edge elimination: intersections are
/// labelled alpha (inside -> outside) and beta (outside -> inside) and each alpha is
/// joined to its beta along the clip line, so the result is one counter-clockwise
/// ring per connected component. The subject must be a simple polygon.
std::vector<Ring> ClipSutherlandHodgmanComponents(std::span<const glm::dvec2> subject,
                                                  std::span<const glm::dvec2> clip);

/// A polygon with holes: rings under the even-odd rule (a point is inside when it is
/// inside an odd number of rings), so holes may be given in either winding. Weiler-
/// Atherton needs integer coordinates with |x|, |y| <= kMaxPolygonCoordinate (scale
/// real data first); rings may touch, share edges or overlap collinearly, but edges of
/// one polygon must not cross each other properly.
using Polygon = std::vector<std::vector<glm::i64vec2>>;

/// 2^29: coordinate differences fit in 30 bits, cross products in 61 and the products
/// of two cross products (exact parameter comparisons) in 122 bits of __int128.
inline constexpr std::int64_t kMaxPolygonCoordinate = std::int64_t{1} << 29;

enum class SetOperation { kIntersection, kUnion, kDifference, kXor };

/// Weiler-Atherton: boundaries are split where they meet, each boundary piece gets
/// the inside/outside state of both polygons on its two sides, the pieces bounding the
/// result of `op` are kept and stitched into rings (outer rings counter-clockwise,
/// holes clockwise). Throws tessera::Error naming `where` on invalid input.
std::vector<Ring> ClipWeilerAtherton(const Polygon& a, const Polygon& b, SetOperation op,
                                     const char* where = "polygon");

/// Total signed area of a set of rings (holes subtract).
double TotalArea(std::span<const Ring> rings);

}  // namespace tessera::geometry
