// Weiler-Atherton set operations: areas agree with Clipper on random concave
// polygons with holes (general position and a small lattice full of collinear and
// shared vertices), inclusion-exclusion, the named degenerate cases, validation.
#include <random>

#include <gtest/gtest.h>

#include "core/core.h"
#include "geometry/clip2d.h"
#include "geometry/polygon_oracle.h"

namespace tessera::geometry {
namespace {

using testing::CheckAgainstClipper;
using testing::IRing;
using testing::RandomPolygon;
constexpr SetOperation kOps[4] = {SetOperation::kIntersection, SetOperation::kUnion,
                                  SetOperation::kDifference, SetOperation::kXor};

TEST(Geometry, WeilerAthertonMatchesClipperInGeneralPosition) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double r = 1e7;
  int checked = 0;
  for (int n = 0; n < 600; ++n) {
    const Polygon a = RandomPolygon(rng, {u(rng) * r + 0.37, u(rng) * r + 0.11}, r, 24);
    const Polygon b = RandomPolygon(rng, {u(rng) * r + 0.73, u(rng) * r + 0.59}, r, 24);
    if (a.empty() || b.empty()) continue;
    ++checked;
    CheckAgainstClipper(a, b, std::int64_t{1} << 20, true, "general", n);
  }
  EXPECT_GT(checked, 450);
}

// The fuzz that breaks fragile implementations: both polygons on a 17 x 17 lattice,
// so vertices land on edges, edges overlap collinearly and vertices are shared.
TEST(Geometry, WeilerAthertonMatchesClipperOnSmallLattice) {
  std::mt19937_64 rng(32);
  std::uniform_int_distribution<int> g(-3, 3);
  int checked = 0;
  for (int n = 0; n < 2500; ++n) {
    const Polygon a = RandomPolygon(rng, {0.5 * g(rng) + 0.13, 0.5 * g(rng) + 0.29}, 8, 14);
    const Polygon b = n % 5 == 0 ? a
                                 : RandomPolygon(rng, {0.5 * g(rng) + 0.21, 0.5 * g(rng) + 0.07},
                                                 8, 14);
    if (a.empty() || b.empty()) continue;
    ++checked;
    CheckAgainstClipper(a, b, std::int64_t{1} << 40, false, "lattice", n);
  }
  EXPECT_GT(checked, 1800);
}

Polygon Rect(std::int64_t x0, std::int64_t y0, std::int64_t x1, std::int64_t y1) {
  return {{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}};
}

struct Expect { double intersection, union_, difference; std::size_t union_rings; };

void CheckCase(const Polygon& a, const Polygon& b, Expect e, const char* name) {
  EXPECT_DOUBLE_EQ(TotalArea(ClipWeilerAtherton(a, b, SetOperation::kIntersection)),
                   e.intersection) << name;
  const std::vector<Ring> u = ClipWeilerAtherton(a, b, SetOperation::kUnion);
  EXPECT_DOUBLE_EQ(TotalArea(u), e.union_) << name;
  EXPECT_EQ(u.size(), e.union_rings) << name;
  EXPECT_DOUBLE_EQ(TotalArea(ClipWeilerAtherton(a, b, SetOperation::kDifference)),
                   e.difference) << name;
}

// Areas by hand for the degenerate configurations the issue lists.
TEST(Geometry, WeilerAthertonDegenerateCases) {
  CheckCase(Rect(0, 0, 2, 2), Rect(0, 0, 2, 2), {4, 4, 0, 1}, "identical");
  CheckCase(Rect(0, 0, 2, 2), Rect(2, 0, 4, 2), {0, 8, 4, 1}, "shared edge");
  CheckCase(Rect(0, 0, 2, 2), Rect(2, 1, 4, 3), {0, 8, 4, 1}, "partly shared edge");
  CheckCase(Rect(0, 0, 2, 2), Rect(2, 2, 4, 4), {0, 8, 4, 2}, "shared corner");
  CheckCase(Rect(0, 0, 2, 2), Rect(5, 5, 6, 6), {0, 5, 4, 2}, "disjoint");
  CheckCase(Rect(0, 0, 4, 4), Rect(1, 1, 2, 2), {1, 16, 15, 1}, "one inside the other");
  CheckCase(Rect(1, 1, 2, 2), Rect(0, 0, 4, 4), {1, 16, 0, 1}, "inside, reversed");
  CheckCase(Rect(0, 0, 4, 4), Rect(0, 1, 2, 2), {2, 16, 14, 1}, "inside touching an edge");
  const Polygon triangle = {{{0, 0}, {4, 0}, {2, 2}}};  // apex on the square's edge
  CheckCase(triangle, Rect(0, 2, 4, 4), {0, 12, 4, 2}, "vertex on edge");
  // A square with a square hole: the hole is given clockwise or counter-clockwise.
  const Polygon holed = {Rect(0, 0, 4, 4)[0], Rect(1, 1, 3, 3)[0]};
  CheckCase(holed, Rect(1, 1, 3, 3), {0, 16, 12, 1}, "hole filled exactly");
  CheckCase(holed, Rect(0, 0, 2, 4), {6, 14, 6, 2}, "half over a hole");
  // Difference leaving a hole: outer ring counter-clockwise, hole clockwise.
  const std::vector<Ring> d =
      ClipWeilerAtherton(Rect(0, 0, 4, 4), Rect(1, 1, 3, 3), SetOperation::kDifference);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_DOUBLE_EQ(std::max(SignedArea(d[0]), SignedArea(d[1])), 16.0);
  EXPECT_DOUBLE_EQ(std::min(SignedArea(d[0]), SignedArea(d[1])), -4.0);
  // Doubled edges cancel under even-odd; empty inputs give empty results.
  EXPECT_TRUE(ClipWeilerAtherton({}, Rect(0, 0, 1, 1), SetOperation::kIntersection).empty());
  EXPECT_DOUBLE_EQ(TotalArea(ClipWeilerAtherton({}, Rect(0, 0, 1, 1), SetOperation::kUnion)), 1);
}

// Arbitrary rings on a 5 x 5 lattice: repeated vertices, two-vertex rings, doubled
// and overlapping edges, touching rings. Each input either is refused with an Error
// (edges of one polygon cross) or agrees with Clipper; nothing crashes or hangs.
// Xor is checked as Clipper's union minus its intersection: on such input Clipper's
// own xor can disagree with its union and intersection (seen: A = 3.5, B = 6.5,
// A and B = 1.6, A or B = 8.4, Clipper's xor 6.5 instead of 6.8).
TEST(Geometry, WeilerAthertonArbitraryLatticeRingsNeverBreak) {
  std::mt19937_64 rng(34);
  std::uniform_int_distribution<int> g(0, 4);
  auto random_polygon = [&] {
    Polygon p(1 + rng() % 2);
    for (auto& ring : p) {
      const int n = 2 + int(rng() % 5);
      for (int i = 0; i < n; ++i) ring.push_back({g(rng), g(rng)});
    }
    return p;
  };
  constexpr std::int64_t kScale = std::int64_t{1} << 40;
  int accepted = 0;
  for (int n = 0; n < 6000; ++n) {
    const Polygon a = random_polygon(), b = random_polygon();
    double area[4];
    try {
      for (int k = 0; k < 4; ++k) area[k] = TotalArea(ClipWeilerAtherton(a, b, kOps[k]));
    } catch (const Error&) {
      continue;
    }
    ++accepted;
    double want[4];
    for (int k = 0; k < 3; ++k) want[k] = testing::ClipperOperation(a, b, kOps[k], kScale).area;
    want[3] = want[1] - want[0];
    for (int k = 0; k < 4; ++k) {
      EXPECT_TRUE(testing::AreasAgree(area[k], want[k], 1.0)) << n << " op " << k;
    }
  }
  EXPECT_GT(accepted, 1000);
}

TEST(Geometry, WeilerAthertonIsDeterministic) {
  std::mt19937_64 rng(33);
  Polygon a, b;
  while (a.empty()) a = RandomPolygon(rng, {0.13, 0.29}, 9, 14);
  while (b.empty()) b = RandomPolygon(rng, {1.21, -0.93}, 9, 14);
  for (SetOperation op : kOps) {
    EXPECT_EQ(ClipWeilerAtherton(a, b, op), ClipWeilerAtherton(a, b, op));
  }
}

TEST(Geometry, WeilerAthertonRejectsBadInput) {
  const Polygon bowtie = {{{0, 0}, {2, 2}, {2, 0}, {0, 2}}};
  EXPECT_THROW(ClipWeilerAtherton(bowtie, Rect(0, 0, 1, 1), SetOperation::kUnion), Error);
  const Polygon crossing_rings = {Rect(0, 0, 2, 2)[0], Rect(1, 1, 3, 3)[0]};
  EXPECT_THROW(ClipWeilerAtherton(Rect(0, 0, 1, 1), crossing_rings, SetOperation::kUnion),
               Error);
  const Polygon huge = Rect(0, 0, kMaxPolygonCoordinate + 1, 1);
  EXPECT_THROW(ClipWeilerAtherton(huge, Rect(0, 0, 1, 1), SetOperation::kUnion), Error);
  try {
    ClipWeilerAtherton(bowtie, Rect(0, 0, 1, 1), SetOperation::kUnion, "shapes.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("shapes.json A: ring 0 edge"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace tessera::geometry
