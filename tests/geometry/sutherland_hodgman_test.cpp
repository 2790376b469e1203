// 2D Sutherland-Hodgman against convex polygons: areas agree with Clipper on random
// concave subjects (plain form and ghost-free components), the components are the
// pieces Clipper finds, vertices on clip lines and shared edges, input validation.
#include <random>

#include <gtest/gtest.h>

#include "core/core.h"
#include "geometry/clip2d.h"
#include "geometry/polygon_oracle.h"

namespace tessera::geometry {
namespace {

using testing::IRing;

// Coordinates up to 2^28 (exact in double); Clipper sees them times 2^20.
constexpr std::int64_t kFactor = std::int64_t{1} << 20;

TEST(Geometry, SutherlandHodgmanAreaMatchesClipperOnRandomConcaveSubjects) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double r = double(1 << 27);
  int checked = 0;
  for (int n = 0; n < 1500; ++n) {
    const IRing subject = testing::StarPolygon(rng, {u(rng) * r + 0.37, u(rng) * r + 0.61},
                                               0.2 * r, 1.5 * r, 3 + int(rng() % 30));
    const IRing clip = testing::ConvexPolygon(rng, {u(rng) * r, u(rng) * r}, 1.2 * r,
                                              3 + int(rng() % 9), 0.1);
    if (subject.empty() || clip.empty()) continue;
    ++checked;
    const Ring s = testing::ToReal(subject), c = testing::ToReal(clip);
    const testing::ClipperResult want = testing::ClipperOperation(
        {subject}, {clip}, SetOperation::kIntersection, kFactor);
    const double scale = std::abs(SignedArea(s));
    const Ring plain = ClipSutherlandHodgman(s, c);
    EXPECT_TRUE(testing::AreasAgree(std::abs(SignedArea(plain)), want.area, scale)) << n;
    const std::vector<Ring> parts = ClipSutherlandHodgmanComponents(s, c);
    EXPECT_TRUE(testing::AreasAgree(TotalArea(parts), want.area, scale)) << n;
    // General position (real-valued centres): pieces never touch, so Clipper's outer
    // rings are exactly the connected components.
    EXPECT_EQ(int(parts.size()), want.outer_rings) << n;
    for (const Ring& p : parts) EXPECT_GT(SignedArea(p), 0.0) << n;
  }
  EXPECT_GT(checked, 1000);
}

// A comb with three teeth pointing down, clipped by a window across the teeth only:
// plain Sutherland-Hodgman returns one ring whose ghost edges run along the window's
// top, the component form returns the three tooth pieces (areas by hand).
TEST(Geometry, SutherlandHodgmanGhostEdgesSplitIntoComponents) {
  const Ring comb = {{0, 10}, {0, 0}, {1, 0}, {1, 8}, {2, 8}, {2, 0}, {3, 0},
                     {3, 8}, {4, 8}, {4, 0}, {5, 0}, {5, 10}};
  const Ring window = {{-1, -1}, {6, -1}, {6, 4}, {-1, 4}};
  const Ring plain = ClipSutherlandHodgman(comb, window);
  EXPECT_DOUBLE_EQ(std::abs(SignedArea(plain)), 3 * 4.0);
  const std::vector<Ring> parts = ClipSutherlandHodgmanComponents(comb, window);
  ASSERT_EQ(parts.size(), 3u);
  for (const Ring& p : parts) {
    EXPECT_DOUBLE_EQ(SignedArea(p), 4.0);
    for (glm::dvec2 v : p) EXPECT_TRUE(v.y >= 0 && v.y <= 4 && v.x >= 0 && v.x <= 5);
  }
  // Clockwise input gives the same components (outputs are counter-clockwise).
  const Ring reversed(comb.rbegin(), comb.rend());
  const std::vector<Ring> again = ClipSutherlandHodgmanComponents(reversed, window);
  ASSERT_EQ(again.size(), 3u);
  for (const Ring& p : again) EXPECT_DOUBLE_EQ(SignedArea(p), 4.0);
}

// Small lattice: subject vertices on clip lines, edges along clip edges, the clip
// polygon itself as subject. Areas still agree (components may touch here, so only
// the total and positivity are checked).
TEST(Geometry, SutherlandHodgmanDegenerateLatticeCases) {
  std::mt19937_64 rng(22);
  std::uniform_int_distribution<int> g(-6, 6);
  for (int n = 0; n < 3000; ++n) {
    const IRing subject = testing::StarPolygon(rng, {0.13 + g(rng) * 0.1, 0.29}, 2, 7,
                                               4 + int(rng() % 12));
    std::int64_t x0 = g(rng), x1 = g(rng), y0 = g(rng), y1 = g(rng);
    if (x0 == x1 || y0 == y1 || subject.empty()) continue;
    if (x0 > x1) std::swap(x0, x1);
    if (y0 > y1) std::swap(y0, y1);
    const IRing clip = n % 3 == 0 ? IRing{{x0, y0}, {x1, y0}, {x0, y1}}
                                  : IRing{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
    const Ring s = testing::ToReal(subject), c = testing::ToReal(clip);
    const double want = testing::ClipperOperation({subject}, {clip}, SetOperation::kIntersection,
                                                  std::int64_t{1} << 40).area;
    const double scale = std::abs(SignedArea(s));
    EXPECT_TRUE(testing::AreasAgree(std::abs(SignedArea(ClipSutherlandHodgman(s, c))), want,
                                    scale)) << n;
    const std::vector<Ring> parts = ClipSutherlandHodgmanComponents(s, c);
    EXPECT_TRUE(testing::AreasAgree(TotalArea(parts), want, scale)) << n;
    for (const Ring& p : parts) EXPECT_GT(SignedArea(p), 0.0) << n;
  }
  const Ring square = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  EXPECT_DOUBLE_EQ(TotalArea(ClipSutherlandHodgmanComponents(square, square)), 4.0);
  const Ring beside = {{2, 0}, {4, 0}, {4, 2}, {2, 2}};  // shares an edge, no area
  EXPECT_TRUE(ClipSutherlandHodgmanComponents(beside, square).empty());
}

TEST(Geometry, SutherlandHodgmanRejectsBadClipPolygons) {
  const Ring subject = {{0, 0}, {1, 0}, {0, 1}};
  const Ring concave = {{0, 0}, {4, 0}, {1, 1}, {0, 4}};
  const Ring star = {{0, 3}, {2, -3}, {-3, 1}, {3, 1}, {-2, -3}};  // pentagram
  const Ring flat = {{0, 0}, {1, 1}, {2, 2}};
  EXPECT_THROW(ClipSutherlandHodgman(subject, concave), Error);
  EXPECT_THROW(ClipSutherlandHodgman(subject, star), Error);
  EXPECT_THROW(ClipSutherlandHodgmanComponents(subject, flat), Error);
  const Ring nan_subject = {{0, 0}, {NAN, 0}, {0, 1}};
  EXPECT_THROW(ClipSutherlandHodgman(nan_subject, subject), Error);
}

}  // namespace
}  // namespace tessera::geometry
