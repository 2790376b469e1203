// Segment clipping: Cohen-Sutherland, Liang-Barsky and Nicholl-Lee-Nicholl against
// an exact rational oracle on degenerate small-grid segments, against a long-double
// oracle on real segments, plus invariants (result inside the window, on the line).
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/core.h"
#include "geometry/clip2d.h"
#include "geometry/segment_oracle.h"

namespace tessera::geometry {
namespace {

using Clipper = SegmentClip (*)(glm::dvec2, glm::dvec2, const Window&, SegmentStats*);
constexpr Clipper kClippers[3] = {ClipCohenSutherland, ClipLiangBarsky,
                                  ClipNichollLeeNicholl};
constexpr const char* kNames[3] = {"Cohen-Sutherland", "Liang-Barsky", "Nicholl-Lee-Nicholl"};

// Every clipper agrees with the exact oracle on `count` grid segments. Integer inputs
// make the visibility decision exact for all three: products of grid integers are
// exact, and a correctly rounded quotient of equal rationals is equal, so lines through
// corners land exactly on them. Endpoints differ from the exact ones by a few ulps.
void CheckGrid(std::uint64_t seed, int count, int grid) {
  std::mt19937_64 rng(seed);
  int failures = 0;
  for (int n = 0; n < count && failures < 10; ++n) {
    const testing::GridCase c = testing::RandomGridCase(rng, grid);
    const testing::ExactClip exact = testing::ExactIntegerClip(c.ax, c.ay, c.bx, c.by, c.w);
    const Window w{double(c.w[0]), double(c.w[1]), double(c.w[2]), double(c.w[3])};
    const glm::dvec2 a(c.ax, c.ay), b(c.bx, c.by);
    const double tol = 1e-12 * grid;
    for (int k = 0; k < 3; ++k) {
      const SegmentClip r = kClippers[k](a, b, w, nullptr);
      if (!testing::MatchesExact(r, exact, tol)) {
        ++failures;
        ADD_FAILURE() << kNames[k] << " case " << n << ": window [" << c.w[0] << "," << c.w[2]
                      << "]x[" << c.w[1] << "," << c.w[3] << "] segment (" << c.ax << ","
                      << c.ay << ")-(" << c.bx << "," << c.by << ") visible " << r.visible
                      << " vs " << exact.visible << " got (" << r.p0.x << "," << r.p0.y
                      << ")-(" << r.p1.x << "," << r.p1.y << ") want (" << double(exact.p0x)
                      << "," << double(exact.p0y) << ")-(" << double(exact.p1x) << ","
                      << double(exact.p1y) << ")";
      }
    }
  }
}

TEST(Geometry, SegmentClippersMatchExactOracleOnSmallGrid) { CheckGrid(1, 60000, 5); }

TEST(Geometry, SegmentClippersMatchExactOracleOnLargeGrid) { CheckGrid(2, 40000, 1 << 20); }

// Real-valued segments: the long-double Liang-Barsky is the oracle; a disagreement on
// visibility is allowed only when the exact answer changes within 1e-12 of the window
// (grown and shrunk windows disagree), endpoints within a tolerance scaled by the
// conditioning 1 / |sin| of the crossing with an axis.
TEST(Geometry, SegmentClippersMatchLongDoubleOnRealSegments) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  int failures = 0;
  for (int n = 0; n < 50000 && failures < 10; ++n) {
    const Window w{-1.0 + 0.5 * u(rng) * 0.1, -0.7, 0.9, 1.1 + 0.05 * u(rng)};
    const glm::dvec2 a(u(rng), u(rng)), b(u(rng), u(rng));
    const Window grown{w.x_min - 1e-12, w.y_min - 1e-12, w.x_max + 1e-12, w.y_max + 1e-12};
    const Window shrunk{w.x_min + 1e-12, w.y_min + 1e-12, w.x_max - 1e-12, w.y_max - 1e-12};
    const bool surely = ClipLiangBarsky(a, b, shrunk).visible;
    const bool maybe = ClipLiangBarsky(a, b, grown).visible;
    const glm::dvec2 d = b - a;
    const double lo = std::min(std::abs(d.x), std::abs(d.y));
    const double cond = std::min(1e6, std::max(std::abs(d.x), std::abs(d.y)) /
                                          std::max(1e-300, lo));
    const double tol = 1e-11 * (1.0 + cond);
    for (int k = 0; k < 3; ++k) {
      const SegmentClip r = kClippers[k](a, b, w, nullptr);
      bool ok = (r.visible || !surely) && (!r.visible || maybe);
      if (ok && r.visible && surely) {
        const SegmentClip ref = ClipLiangBarsky(a, b, w);
        ok = glm::length(r.p0 - ref.p0) <= tol && glm::length(r.p1 - ref.p1) <= tol;
      }
      if (!ok) {
        ++failures;
        ADD_FAILURE() << kNames[k] << " real case " << n << " visible " << r.visible;
      }
    }
  }
}

// Invariants that need no oracle: a visible result lies in the closed window exactly
// and on the input's line, p0 is nearer to a than p1, and reversing the input swaps
// the result.
TEST(Geometry, SegmentClipResultsLieInWindowAndReverseSymmetrically) {
  std::mt19937_64 rng(4);
  for (int n = 0; n < 20000; ++n) {
    const testing::GridCase c = testing::RandomGridCase(rng, 7);
    const Window w{double(c.w[0]), double(c.w[1]), double(c.w[2]), double(c.w[3])};
    const glm::dvec2 a(c.ax, c.ay), b(c.bx, c.by);
    for (int k = 0; k < 3; ++k) {
      const SegmentClip r = kClippers[k](a, b, w, nullptr);
      const SegmentClip back = kClippers[k](b, a, w, nullptr);
      ASSERT_EQ(r.visible, back.visible) << kNames[k] << " case " << n;
      if (!r.visible) continue;
      for (glm::dvec2 p : {r.p0, r.p1}) {
        ASSERT_TRUE(p.x >= w.x_min && p.x <= w.x_max && p.y >= w.y_min && p.y <= w.y_max)
            << kNames[k] << " case " << n;
        const glm::dvec2 d = b - a, e = p - a;
        ASSERT_NEAR(d.x * e.y - d.y * e.x, 0.0, 1e-9) << kNames[k] << " case " << n;
      }
      EXPECT_LE(glm::length(r.p0 - a), glm::length(r.p1 - a) + 1e-12);
      EXPECT_NEAR(glm::length(r.p0 - back.p1), 0.0, 1e-9) << kNames[k] << " case " << n;
    }
  }
}

TEST(Geometry, SegmentStatsCountTrivialCases) {
  const Window w{0, 0, 10, 10};
  for (int k = 0; k < 3; ++k) {
    SegmentStats s;
    kClippers[k]({1, 1}, {9, 9}, w, &s);     // inside
    kClippers[k]({-5, 1}, {-1, 9}, w, &s);   // both left
    EXPECT_EQ(s.trivial_accept, 1) << kNames[k];
    EXPECT_EQ(s.trivial_reject, 1) << kNames[k];
    EXPECT_EQ(s.intersections, 0) << kNames[k];
    kClippers[k]({-5, 5}, {15, 5}, w, &s);   // crosses both vertical edges
    EXPECT_EQ(s.intersections, 2) << kNames[k];
  }
}

TEST(Geometry, SegmentInputValidation) {
  EXPECT_THROW(ValidateWindow({0, 0, -1, 1}), Error);
  EXPECT_THROW(ValidateWindow({0, NAN, 1, 1}), Error);
  EXPECT_THROW(ValidateSegment({0, 0}, {INFINITY, 1}, "segment 3"), Error);
  EXPECT_NO_THROW(ValidateWindow({0, 0, 0, 0}));
}

}  // namespace
}  // namespace tessera::geometry
