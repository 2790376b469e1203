// Segment clipping on millions of random segments against the exact rational oracle
// (the fast suite runs the same check on 100k).
#include <random>

#include <gtest/gtest.h>

#include "geometry/clip2d.h"
#include "geometry/segment_oracle.h"

namespace tessera::geometry {
namespace {

TEST(GeometrySlow, SegmentClippersMatchExactOracleOnMillionsOfSegments) {
  using Clipper = SegmentClip (*)(glm::dvec2, glm::dvec2, const Window&, SegmentStats*);
  const Clipper clippers[3] = {ClipCohenSutherland, ClipLiangBarsky, ClipNichollLeeNicholl};
  std::mt19937_64 rng(11);
  long long mismatches = 0;
  for (int n = 0; n < 10'000'000; ++n) {
    const int grid = n % 3 == 0 ? 3 : n % 3 == 1 ? 40 : (1 << 24);
    const testing::GridCase c = testing::RandomGridCase(rng, grid);
    const testing::ExactClip exact = testing::ExactIntegerClip(c.ax, c.ay, c.bx, c.by, c.w);
    const Window w{double(c.w[0]), double(c.w[1]), double(c.w[2]), double(c.w[3])};
    const double tol = 1e-12 * grid;
    for (const Clipper clip : clippers) {
      const SegmentClip r = clip({double(c.ax), double(c.ay)}, {double(c.bx), double(c.by)},
                                 w, nullptr);
      if (!testing::MatchesExact(r, exact, tol) && ++mismatches <= 5) {
        ADD_FAILURE() << "case " << n << " grid " << grid;
      }
    }
  }
  EXPECT_EQ(mismatches, 0);
}

}  // namespace
}  // namespace tessera::geometry
