// Test support for polygon clipping: random simple polygons (star-shaped around a
// centre that is not a lattice point, so integer vertices never share a ray), convex
// polygons, and Clipper (integer coordinates) as the area oracle of the set operations.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <polyclipping/clipper.hpp>

#include "geometry/clip2d.h"

namespace tessera::geometry::testing {

using IRing = std::vector<glm::i64vec2>;

/// A simple star-shaped polygon with integer vertices: `count` polar samples around
/// `centre` with radii in [r_min, r_max], rounded to the lattice, sorted by angle and
/// deduplicated. Returns an empty ring when rounding left a gap of pi or more.
inline IRing StarPolygon(std::mt19937_64& rng, glm::dvec2 centre, double r_min, double r_max,
                         int count) {
  std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI), radius(r_min, r_max);
  std::vector<std::pair<double, glm::i64vec2>> pts;
  for (int i = 0; i < count; ++i) {
    const double a = angle(rng), r = radius(rng);
    const glm::i64vec2 p(std::llround(centre.x + r * std::cos(a)),
                         std::llround(centre.y + r * std::sin(a)));
    pts.push_back({std::atan2(p.y - centre.y, p.x - centre.x), p});
  }
  std::sort(pts.begin(), pts.end(), [](const auto& x, const auto& y) {
    return x.first < y.first;
  });
  IRing ring;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (i > 0 && pts[i].first == pts[i - 1].first) continue;
    ring.push_back(pts[i].second);
  }
  if (ring.size() < 3) return {};
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const glm::dvec2 u = glm::dvec2(ring[i]) - centre;
    const glm::dvec2 v = glm::dvec2(ring[(i + 1) % ring.size()]) - centre;
    if (u.x * v.y - u.y * v.x <= 0.0) return {};  // gap of pi or more: not star-shaped
  }
  return ring;
}

/// A convex polygon: points on a circle at sorted random angles at least `min_gap`
/// apart (so rounding to the lattice cannot make it concave at radius >> 1).
inline IRing ConvexPolygon(std::mt19937_64& rng, glm::dvec2 centre, double r, int count,
                           double min_gap) {
  std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI);
  std::vector<double> a;
  for (int i = 0; i < count; ++i) a.push_back(angle(rng));
  std::sort(a.begin(), a.end());
  IRing ring;
  double last = -1e9;
  for (double t : a) {
    if (t - last < min_gap || (!ring.empty() && a.front() + 2 * M_PI - t < min_gap)) continue;
    ring.push_back({std::llround(centre.x + r * std::cos(t)),
                    std::llround(centre.y + r * std::sin(t))});
    last = t;
  }
  return ring.size() >= 3 ? ring : IRing{};
}

inline Ring ToReal(const IRing& r) {
  Ring out;
  for (const glm::i64vec2& p : r) out.push_back(glm::dvec2(p));
  return out;
}

inline ClipperLib::Paths ToClipper(const Polygon& p, std::int64_t factor) {
  ClipperLib::Paths paths;
  for (const IRing& ring : p) {
    ClipperLib::Path path;
    for (const glm::i64vec2& v : ring) path.push_back({v.x * factor, v.y * factor});
    paths.push_back(path);
  }
  return paths;
}

struct ClipperResult {
  double area = 0.0;   // divided by factor^2
  int outer_rings = 0;  // rings with positive orientation
};

/// Clipper's even-odd set operation on the polygons scaled by `factor`, so that its
/// rounding of intersection points to integers is negligible against the area.
inline ClipperResult ClipperOperation(const Polygon& a, const Polygon& b, SetOperation op,
                                      std::int64_t factor) {
  ClipperLib::Clipper c;
  c.AddPaths(ToClipper(a, factor), ClipperLib::ptSubject, true);
  c.AddPaths(ToClipper(b, factor), ClipperLib::ptClip, true);
  const ClipperLib::ClipType type = op == SetOperation::kIntersection ? ClipperLib::ctIntersection
                                    : op == SetOperation::kUnion      ? ClipperLib::ctUnion
                                    : op == SetOperation::kDifference ? ClipperLib::ctDifference
                                                                      : ClipperLib::ctXor;
  ClipperLib::Paths out;
  c.Execute(type, out, ClipperLib::pftEvenOdd, ClipperLib::pftEvenOdd);
  ClipperResult r;
  const double f2 = double(factor) * double(factor);
  for (const ClipperLib::Path& path : out) {
    const double area = ClipperLib::Area(path);
    r.area += area / f2;
    if (area > 0) ++r.outer_rings;
  }
  return r;
}

inline ::testing::AssertionResult AreasAgree(double got, double want, double scale) {
  if (std::abs(got - want) <= 1e-9 * std::max(std::abs(want), scale)) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "area " << got << " but Clipper gives " << want;
}

constexpr SetOperation kAllOperations[4] = {SetOperation::kIntersection, SetOperation::kUnion,
                                             SetOperation::kDifference, SetOperation::kXor};

inline double EvenOddArea(const Polygon& p) {
  // Nested rings alternate orientation in the even-odd reading; the generators below
  // give outer rings and holes around one centre, so |outer| - |holes| is the area.
  double area = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double a = std::abs(SignedArea(ToReal(p[i])));
    area += i == 0 ? a : -a;
  }
  return area;
}

// A star-shaped polygon, with a star-shaped hole around the same centre one time in
// two. The hole's vertices stay a lattice unit inside the outer ring's nearest edge, so
// (the disk being convex) the rings cannot cross.
inline Polygon RandomPolygon(std::mt19937_64& rng, glm::dvec2 centre, double r, int max_count) {
  const IRing outer = StarPolygon(rng, centre, 0.6 * r, r, 3 + int(rng() % max_count));
  if (outer.empty()) return {};
  if (rng() % 2) return {outer};
  double nearest = r;
  for (std::size_t i = 0; i < outer.size(); ++i) {
    const glm::dvec2 p(outer[i]), q(outer[(i + 1) % outer.size()]);
    const double t = std::clamp(glm::dot(centre - p, q - p) / glm::dot(q - p, q - p), 0.0, 1.0);
    nearest = std::min(nearest, glm::length(p + t * (q - p) - centre));
  }
  const double r_max = nearest - 1.5;
  if (r_max < 1.0) return {outer};
  const IRing hole = StarPolygon(rng, centre, 0.3 * r_max, r_max, 3 + int(rng() % 8));
  if (hole.empty()) return {outer};
  return {outer, hole};
}

/// Weiler-Atherton's four operations against Clipper, plus inclusion-exclusion.
inline void CheckAgainstClipper(const Polygon& a, const Polygon& b, std::int64_t factor,
                         bool general_position, const char* label, int n) {
  const double scale = std::max(EvenOddArea(a), EvenOddArea(b));
  double areas[4];
  for (int k = 0; k < 4; ++k) {
    const std::vector<Ring> rings = ClipWeilerAtherton(a, b, kAllOperations[k]);
    const ClipperResult want = ClipperOperation(a, b, kAllOperations[k], factor);
    areas[k] = TotalArea(rings);
    EXPECT_TRUE(AreasAgree(areas[k], want.area, scale)) << label << " " << n << " op " << k;
    // Xor pieces touch at the crossings, so only the other operations count rings.
    if (general_position && kAllOperations[k] != SetOperation::kXor) {
      int outer = 0;
      for (const Ring& r : rings) outer += SignedArea(r) > 0.0;
      EXPECT_EQ(outer, want.outer_rings) << label << " " << n << " op " << k;
    }
  }
  // Inclusion-exclusion, independent of Clipper.
  const double area_a = EvenOddArea(a), area_b = EvenOddArea(b);
  EXPECT_NEAR(areas[1] + areas[0], area_a + area_b, 1e-9 * scale) << label << " " << n;
  EXPECT_NEAR(areas[2], area_a - areas[0], 1e-9 * scale) << label << " " << n;
  EXPECT_NEAR(areas[3], areas[1] - areas[0], 1e-9 * scale) << label << " " << n;
}

}  // namespace tessera::geometry::testing
