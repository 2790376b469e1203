// The integer primitives: snapping (halves, negatives, error bound), the
// top-left rule on named edges, shared edges in every orientation against an
// independent perturbation oracle, and random fans covering each sample of
// their interior exactly once.
#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <utility>

#include <gtest/gtest.h>

#include "raster/detail/fixed.h"

namespace tessera::raster::detail {
namespace {

using Tri = std::array<FixedPoint, 3>;

// Coverage as the rasterizer decides it: orient to positive area, then the
// three biased edge functions.
bool Covers(Tri v, std::int64_t x, std::int64_t y) {
  const std::int64_t area = TwiceSignedArea(v[0], v[1], v[2]);
  if (area == 0) return false;
  if (area < 0) std::swap(v[1], v[2]);
  return TriangleCovers(MakeTriangleEdges(v), x, y);
}

// Independent oracle of the fill rule: the sample moved by (ε, ε²) must be
// strictly inside. Exact with ε = 1/K in coordinates scaled by K² (K = 2^12;
// inputs below 2^11 keep the scaled cross products in __int128 and the
// perturbation too small to cross any edge that does not pass through p).
bool PerturbedInside(const Tri& v, std::int64_t x, std::int64_t y) {
  constexpr __int128 kK = 4096;
  const __int128 px = (static_cast<__int128>(x) * kK + 1) * kK;
  const __int128 py = static_cast<__int128>(y) * kK * kK + 1;
  int pos = 0, neg = 0;
  for (int i = 0; i < 3; ++i) {
    const FixedPoint& a = v[i];
    const FixedPoint& b = v[(i + 1) % 3];
    const __int128 ax = a.x * kK * kK, ay = a.y * kK * kK;
    const __int128 e = (b.x - a.x) * kK * kK * (py - ay) - (b.y - a.y) * kK * kK * (px - ax);
    pos += e > 0;
    neg += e < 0;
  }
  return pos == 3 || neg == 3;
}

TEST(Raster, SnapRoundsHalvesAwayFromZero) {
  for (int bits : {4, 8, 12, 16}) {
    const double unit = std::ldexp(1.0, -bits);
    for (std::int64_t k : {0, 1, 2, 7, 1000}) {
      const double half = (static_cast<double>(k) + 0.5) * unit;
      EXPECT_EQ(SnapToFixed(half, bits), k + 1) << bits;
      EXPECT_EQ(SnapToFixed(-half, bits), -(k + 1)) << bits;
      EXPECT_EQ(SnapToFixed(std::nextafter(half, 0.0), bits), k) << bits;
      EXPECT_EQ(SnapToFixed(-std::nextafter(half, 0.0), bits), -k) << bits;
    }
  }
}

TEST(Raster, SnapErrorIsAtMostHalfAUnit) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-20000.0, 20000.0);
  for (int bits : {4, 8, 12, 16}) {
    const double unit = std::ldexp(1.0, -bits);
    for (int i = 0; i < 10000; ++i) {
      const double x = u(rng);
      const std::int64_t f = SnapToFixed(x, bits);
      EXPECT_LE(std::abs(static_cast<double>(f) * unit - x), 0.5 * unit);
      EXPECT_EQ(SnapToFixed(-x, bits), -f);
    }
  }
}

TEST(Raster, SamplePositionsAreExactOnEveryGrid) {
  for (int bits : {4, 8, 12, 16}) {
    for (int k = 0; k < 16; ++k) {
      const std::int64_t o = OffsetToFixed(k / 16.0, bits);
      EXPECT_EQ(o * 16, static_cast<std::int64_t>(k) << bits);
      EXPECT_EQ(SampleToFixed(5, o, bits), (std::int64_t{5} << bits) + o);
    }
  }
}

TEST(Raster, TopLeftRuleOnNamedEdges) {
  // Positive (clockwise on screen, y down) triangle with a top edge (0,0)-(4,0)
  // going right, a left edge (0,4)-(0,0) going up, and a right hypotenuse.
  const Tri top_left{{{0, 0}, {4, 0}, {0, 4}}};
  const auto e = MakeTriangleEdges(top_left);
  EXPECT_EQ(e[2].bias, 0);   // top
  EXPECT_EQ(e[1].bias, 0);   // left
  EXPECT_EQ(e[0].bias, -1);  // right
  EXPECT_TRUE(Covers(top_left, 2, 0));   // on the top edge
  EXPECT_TRUE(Covers(top_left, 0, 2));   // on the left edge
  EXPECT_FALSE(Covers(top_left, 2, 2));  // on the hypotenuse
  EXPECT_TRUE(Covers(top_left, 0, 0));   // top-left corner
  EXPECT_FALSE(Covers(top_left, 4, 0));  // touches the right edge
  EXPECT_FALSE(Covers(top_left, 0, 4));
  // A bottom edge (4,4)-(0,4) going left is neither top nor left.
  const Tri bottom{{{0, 4}, {2, 0}, {4, 4}}};
  EXPECT_FALSE(Covers(bottom, 2, 4));
  EXPECT_TRUE(Covers(bottom, 1, 2));    // on the left edge (0,4)-(2,0)
  EXPECT_FALSE(Covers(bottom, 3, 2));   // on the right edge (2,0)-(4,4)
  EXPECT_TRUE(Covers(bottom, 2, 3));    // strictly inside
  // Winding does not matter.
  const Tri reversed{{top_left[0], top_left[2], top_left[1]}};
  for (std::int64_t y = -1; y <= 5; ++y) {
    for (std::int64_t x = -1; x <= 5; ++x) {
      EXPECT_EQ(Covers(reversed, x, y), Covers(top_left, x, y));
    }
  }
}

// Two triangles on either side of the edge a-b; every grid point of their
// bounding box is a sample position (on a 4-bit grid with 1/16-px offsets).
void CheckSharedEdge(FixedPoint a, FixedPoint b, FixedPoint c, FixedPoint d) {
  ASSERT_LT(TwiceSignedArea(a, b, c) * TwiceSignedArea(a, b, d), 0) << "c, d on one side";
  const Tri windings[4][2] = {{{a, b, c}, {b, a, d}},
                              {{a, c, b}, {b, a, d}},
                              {{a, b, c}, {a, b, d}},
                              {{c, a, b}, {d, a, b}}};
  for (const auto& pair : windings) {
    const std::int64_t lo_x = std::min({a.x, b.x, c.x, d.x}), hi_x = std::max({a.x, b.x, c.x, d.x});
    const std::int64_t lo_y = std::min({a.y, b.y, c.y, d.y}), hi_y = std::max({a.y, b.y, c.y, d.y});
    int on_edge = 0;
    for (std::int64_t y = lo_y - 1; y <= hi_y + 1; ++y) {
      for (std::int64_t x = lo_x - 1; x <= hi_x + 1; ++x) {
        const bool c1 = Covers(pair[0], x, y), c2 = Covers(pair[1], x, y);
        ASSERT_EQ(c1, PerturbedInside(pair[0], x, y)) << x << "," << y;
        ASSERT_EQ(c2, PerturbedInside(pair[1], x, y)) << x << "," << y;
        const FixedPoint p{x, y};
        const bool on_line = TwiceSignedArea(a, b, p) == 0;
        const bool within = std::min(a.x, b.x) <= x && x <= std::max(a.x, b.x) &&
                            std::min(a.y, b.y) <= y && y <= std::max(a.y, b.y);
        if (!on_line || !within) continue;
        const bool endpoint = (x == a.x && y == a.y) || (x == b.x && y == b.y);
        EXPECT_LE(c1 + c2, 1) << "double hit at " << x << "," << y;
        if (!endpoint) {
          EXPECT_EQ(c1 + c2, 1) << "crack at " << x << "," << y;
          ++on_edge;
        }
      }
    }
    EXPECT_GT(on_edge, 0);
  }
}

TEST(Raster, SharedEdgeCoveredExactlyOnce) {
  CheckSharedEdge({0, 8}, {16, 8}, {5, 0}, {9, 16});    // horizontal: above / below
  CheckSharedEdge({8, 0}, {8, 16}, {0, 5}, {16, 9});    // vertical: left / right
  CheckSharedEdge({0, 0}, {12, 12}, {12, 0}, {0, 12});  // diagonal \ .
  CheckSharedEdge({0, 12}, {12, 0}, {0, 0}, {12, 12});  // diagonal /
  CheckSharedEdge({0, 0}, {14, 6}, {2, 9}, {11, -4});   // general slope
  CheckSharedEdge({3, 3}, {6, 21}, {-5, 10}, {10, 11}); // steep
}

TEST(Raster, FanAroundInteriorVertexCoversEachSampleOnce) {
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> angle_jitter(0.2, 1.0);
  std::uniform_int_distribution<int> radius(2, 40), count(3, 9), flip(0, 1);
  int fans = 0;
  while (fans < 60) {
    const FixedPoint c{radius(rng), radius(rng)};
    const int k = count(rng);
    // Sorted angles with every gap below pi keep c strictly inside.
    std::vector<double> angles;
    double a = 0.0;
    for (int i = 0; i < k; ++i) angles.push_back(a += angle_jitter(rng));
    const double scale = 2.0 * M_PI / (a + angle_jitter(rng));
    std::vector<FixedPoint> ring;
    for (double t : angles) {
      const double r = radius(rng);
      ring.push_back({c.x + std::llround(r * std::cos(t * scale)),
                      c.y + std::llround(r * std::sin(t * scale))});
    }
    std::vector<Tri> fan;
    bool valid = true;
    for (int i = 0; i < k; ++i) {
      Tri t{c, ring[i], ring[(i + 1) % k]};
      valid = valid && TwiceSignedArea(t[0], t[1], t[2]) > 0;  // rounding kept it a fan
      if (flip(rng)) std::swap(t[1], t[2]);
      fan.push_back(t);
    }
    if (!valid) continue;
    ++fans;
    for (std::int64_t y = c.y - 45; y <= c.y + 45; ++y) {
      for (std::int64_t x = c.x - 45; x <= c.x + 45; ++x) {
        const FixedPoint p{x, y};
        int covered = 0;
        bool in_closed = false, on_rim = false;
        for (int i = 0; i < k; ++i) {
          covered += Covers(fan[i], x, y);
          const FixedPoint& u = ring[i];
          const FixedPoint& w = ring[(i + 1) % k];
          in_closed = in_closed || (TwiceSignedArea(c, u, p) >= 0 &&
                                    TwiceSignedArea(u, w, p) >= 0 && TwiceSignedArea(w, c, p) >= 0);
          on_rim = on_rim || (TwiceSignedArea(u, w, p) == 0 && std::min(u.x, w.x) <= x &&
                              x <= std::max(u.x, w.x) && std::min(u.y, w.y) <= y &&
                              y <= std::max(u.y, w.y));
        }
        ASSERT_LE(covered, 1) << "fan " << fans << " at " << x << "," << y;
        if (in_closed && !on_rim) {
          ASSERT_EQ(covered, 1) << "fan " << fans << " at " << x << "," << y;
        }
        if (!in_closed) {
          ASSERT_EQ(covered, 0) << "fan " << fans << " at " << x << "," << y;
        }
      }
    }
  }
}

}  // namespace
}  // namespace tessera::raster::detail
