// The fast precision contract against the exact one (docs/verification.md):
// on random scenes of micro, small and large triangles, both contracts cover
// the same samples; where they keep the same triangle, the fast depth lies
// within its derived bound of the exact plane, and where they keep different
// ones, the two surfaces are within both bounds of each other there. The
// bound comes from compare's exact geometry, not from setup's terms.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "compare/detail/classify.h"
#include "compare/detail/screen_triangle.h"
#include "raster/test_oracle.h"

namespace tessera::raster {
namespace {

// Triangles of three sizes (a pixel of a 96-pixel-wide view at depth 3 is
// ~0.08 units), tilted at random, at depths from 0.5 to 11.
scene::Scene MixedSoup(std::uint64_t seed, int width, int height) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Scene s = testing::MakeScene(width, height, testing::Camera90(12.0));
  for (double size : {0.03, 0.3, 3.0}) {
    scene::Mesh m;
    const int n = size < 1.0 ? 1500 : 60;
    for (int t = 0; t < n; ++t) {
      const glm::dvec3 c(u(rng) * 6, u(rng) * 4, -6 + 5.5 * u(rng));
      testing::AddTriangle(m, c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                           c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                           c + size * glm::dvec3(u(rng), u(rng), u(rng)));
    }
    testing::AddInstance(s, m, glm::dmat4(1.0));
  }
  return s;
}

struct Comparison {
  std::int64_t same = 0;       ///< samples where both keep the same triangle
  std::int64_t differing = 0;  ///< of those, with different stored depths
  double worst_ratio = 0.0;    ///< largest |fast - exact| / allowance
};

// Holds the fast frame against the exact one, sample by sample, into `c`.
void ExpectFastWithinBound(const scene::Scene& s, RenderOptions options,
                           const SamplePattern& pattern, Comparison& c) {
  VisibilityBuffer exact, fast;
  Stats stats;
  options.precision = Precision::kExact;
  RasterizeReference(s, options, pattern, exact, stats);
  options.precision = Precision::kFast;
  RasterizeReference(s, options, pattern, fast, stats);
  compare::detail::TriangleCache cache(s, options.depth);
  for (int y = 0; y < s.height; ++y) {
    for (int x = 0; x < s.width; ++x) {
      for (int k = 0; k < pattern.count(); ++k) {
        const std::size_t i = exact.Index(x, y, k);
        ASSERT_EQ(exact.mesh_id[i] == kNoHit, fast.mesh_id[i] == kNoHit) << "sample " << i;
        if (exact.mesh_id[i] == kNoHit) continue;
        const glm::dvec2 p = exact.SamplePosition(x, y, k);
        const auto& a = cache.Get(fast.mesh_id[i], fast.prim_id[i]);
        const double da = cache.WindowDepthAt(a, p);
        const double ba = compare::detail::FastDepthBound(a, da, options.subpixel_bits);
        const double half_spacing =
            0.5 * DepthResolution(options.depth, std::fmax(exact.depth[i], fast.depth[i]));
        if (exact.mesh_id[i] == fast.mesh_id[i] && exact.prim_id[i] == fast.prim_id[i]) {
          // The exact store is within half a spacing of the plane, the fast
          // one within its bound (f32 formats: stored as computed).
          const double error = std::fabs(static_cast<double>(fast.depth[i]) - exact.depth[i]);
          const double allowance = ba + half_spacing;
          ASSERT_LE(error, allowance) << "sample " << i << " at depth " << da;
          ++c.same;
          c.differing += fast.depth[i] != exact.depth[i] ? 1 : 0;
          c.worst_ratio = std::max(c.worst_ratio, error / allowance);
          continue;
        }
        // Different triangles kept: a depth tie within both bounds (and the
        // rounding of each contract's stored value).
        const auto& b = cache.Get(exact.mesh_id[i], exact.prim_id[i]);
        const double db = cache.WindowDepthAt(b, p);
        const double bb = compare::detail::FastDepthBound(b, db, options.subpixel_bits);
        EXPECT_LE(std::fabs(da - db), ba + bb + 2.0 * half_spacing) << "sample " << i;
      }
    }
  }
}

TEST(RasterFastContract, DepthStaysWithinItsBoundOfTheExactPlane) {
  std::uint64_t seed = 700;
  double worst = 0.0;
  for (DepthFormat depth : {DepthFormat::kF32Reversed, DepthFormat::kF32}) {
    for (int bits : {4, 8, 16}) {
      for (const SamplePattern& pattern : {SamplePattern::Center(), testing::FourSamples()}) {
        const scene::Scene s = MixedSoup(seed++, 96, 64);
        RenderOptions options;
        options.depth = depth;
        options.subpixel_bits = bits;
        options.cull = kCullNone;
        SCOPED_TRACE(std::string(ToString(depth)) + " bits " + std::to_string(bits) +
                     " samples " + std::to_string(pattern.count()));
        Comparison c;
        ExpectFastWithinBound(s, options, pattern, c);
        EXPECT_GT(c.same, 4000);
        // The contracts really differ: fast is not exact under another name.
        EXPECT_GT(c.differing, c.same / 100);
        worst = std::max(worst, c.worst_ratio);
      }
    }
  }
  std::printf("largest fast error: %.3f of its allowance\n", worst);
}

TEST(RasterFastContract, StatsNameTheContractThatRan) {
  const scene::Scene s = MixedSoup(9, 32, 24);
  for (Precision precision : {Precision::kExact, Precision::kFast}) {
    RenderOptions options;
    options.precision = precision;
    VisibilityBuffer vis;
    Stats reference, tiled;
    RasterizeReference(s, options, SamplePattern::Center(), vis, reference);
    RasterizeTiled(s, options, SamplePattern::Center(), vis, tiled);
    EXPECT_EQ(reference.info.at("precision"), ToString(precision));
    EXPECT_EQ(tiled.info.at("precision"), ToString(precision));
  }
}

}  // namespace
}  // namespace tessera::raster
