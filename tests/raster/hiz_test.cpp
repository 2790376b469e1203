// Hierarchical depth (kCullOcclusion in the tiled engine) never changes the
// output: on random scenes of occluders in front of many smaller triangles
// (fixed seeds), the frame with occlusion culling equals the frame without it
// and the reference's, bit for bit, for depth formats, sample patterns,
// thread counts and tile sizes; and it does reject blocks.
#include <bit>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "raster/raster.h"
#include "raster/test_oracle.h"

namespace tessera::raster {
namespace {

// `occluders` large triangles near the camera, then `n` smaller ones behind
// and around them (some crossing the occluders' depth), then copies of the
// first occluders (depth ties with samples already written), in that order
// unless `back_to_front`. `scale` scales the smaller triangles (0.1: about
// one pixel, so that they take the small-triangle path).
scene::Scene OccludedScene(std::uint64_t seed, int occluders, int n, bool back_to_front,
                           double scale = 1.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Scene s = testing::MakeScene(96, 64, testing::Camera90());
  scene::Mesh front, back;
  for (int t = 0; t < occluders; ++t) {
    const glm::dvec3 c(u(rng) * 2.0, u(rng) * 1.5, -2.5 + 0.5 * u(rng));
    testing::AddTriangle(front, c + 2.5 * glm::dvec3(u(rng), u(rng), 0.3 * u(rng)),
                         c + 2.5 * glm::dvec3(u(rng), u(rng), 0.3 * u(rng)),
                         c + 2.5 * glm::dvec3(u(rng), u(rng), 0.3 * u(rng)));
  }
  for (int t = 0; t < n; ++t) {
    const glm::dvec3 c(u(rng) * 6.0, u(rng) * 4.0, -5.0 + 2.8 * u(rng));
    const double size = scale * (0.2 + 0.6 * (u(rng) + 1.0));
    testing::AddTriangle(back, c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                         c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                         c + size * glm::dvec3(u(rng), u(rng), u(rng)));
  }
  testing::AddInstance(s, back_to_front ? back : front, glm::dmat4(1.0));
  testing::AddInstance(s, back_to_front ? front : back, glm::dmat4(1.0));
  testing::AddInstance(s, front, glm::dmat4(1.0));
  return s;
}


// Renders with and without occlusion culling (tiled) and the reference;
// returns the blocks the hierarchical depth rejected (blocks of the descent
// plus small-triangle and narrow boxes).
std::int64_t ExpectOcclusionChangesNothing(const scene::Scene& s, RenderOptions options,
                                           const SamplePattern& pattern) {
  VisibilityBuffer reference, without, with;
  Stats reference_stats, without_stats, with_stats;
  options.cull &= ~std::uint32_t{kCullOcclusion};
  RasterizeReference(s, options, pattern, reference, reference_stats);
  RasterizeTiled(s, options, pattern, without, without_stats);
  options.cull |= kCullOcclusion;
  RasterizeTiled(s, options, pattern, with, with_stats);
  testing::ExpectSameVisibility(reference, without);
  testing::ExpectSameVisibility(without, with);
  EXPECT_EQ(with_stats.counts.at("samples.written"), reference_stats.counts.at("samples.written"));
  EXPECT_EQ(without_stats.counts.at("blocks.rejected_hiz"), 0);
  // A block the depth rejects is one the edges did not: the blocks that
  // reach the samples drop by exactly the rejected ones.
  const std::int64_t rejected = with_stats.counts.at("blocks.rejected_hiz");
  EXPECT_EQ(with_stats.counts.at("blocks.full") + with_stats.counts.at("blocks.partial") +
                rejected,
            without_stats.counts.at("blocks.full") + without_stats.counts.at("blocks.partial"));
  // Small triangles are classified before the depth test, which only skips some.
  EXPECT_EQ(with_stats.counts.at("blocks.direct"), without_stats.counts.at("blocks.direct"));
  EXPECT_EQ(without_stats.counts.at("blocks.direct_rejected_hiz"), 0);
  EXPECT_LE(with_stats.counts.at("blocks.direct_rejected_hiz"),
            with_stats.counts.at("blocks.direct"));
  // So are boxes at most a block wide, which skip the descent either way.
  EXPECT_EQ(with_stats.counts.at("blocks.narrow"), without_stats.counts.at("blocks.narrow"));
  EXPECT_EQ(without_stats.counts.at("blocks.narrow_rejected_hiz"), 0);
  EXPECT_LE(with_stats.counts.at("blocks.narrow_rejected_hiz"),
            with_stats.counts.at("blocks.narrow"));
  return rejected + with_stats.counts.at("blocks.direct_rejected_hiz") +
         with_stats.counts.at("blocks.narrow_rejected_hiz");
}

TEST(RasterHiZ, OcclusionCullingNeverChangesTheFrame) {
  std::int64_t rejected = 0;
  std::uint64_t seed = 100;
  for (DepthFormat depth :
       {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU24, DepthFormat::kU16}) {
    for (bool back_to_front : {false, true}) {
      const scene::Scene s = OccludedScene(seed++, 12, 1500, back_to_front);
      for (Precision precision : {Precision::kExact, Precision::kFast}) {
        RenderOptions options;
        options.depth = depth;
        options.precision = precision;
        options.threads = 2;
        options.tile_px = 32;
        SCOPED_TRACE(std::string(ToString(depth)) + " " + std::string(ToString(precision)) +
                     (back_to_front ? " back to front" : ""));
        const std::int64_t r = ExpectOcclusionChangesNothing(s, options, SamplePattern::Center());
        if (!back_to_front) rejected += r;
      }
    }
  }
  EXPECT_GT(rejected, 0);
}

TEST(RasterHiZ, SameFrameForPatternsThreadsAndTileSizes) {
  const scene::Scene s = OccludedScene(7, 10, 2500, false);
  std::int64_t rejected = 0;
  for (int threads : {1, 2, 7, 16}) {
    for (int tile : {8, 32, 64}) {
      for (const SamplePattern& pattern :
           {SamplePattern::Center(), testing::FourSamples(), *SamplePattern::Standard(8)}) {
        RenderOptions options;
        options.threads = threads;
        options.tile_px = tile;
        options.cull = kCullFrustum | kCullBackface | kCullSmall;
        SCOPED_TRACE("threads " + std::to_string(threads) + " tile " + std::to_string(tile) +
                     " samples " + std::to_string(pattern.count()));
        rejected += ExpectOcclusionChangesNothing(s, options, pattern);
        options.precision = Precision::kFast;
        SCOPED_TRACE("fast");
        rejected += ExpectOcclusionChangesNothing(s, options, pattern);
      }
    }
  }
  EXPECT_GT(rejected, 0);
}

TEST(RasterHiZ, SmallTrianglesBehindOccludersAreRejected) {
  // Pixel-sized triangles behind large occluders: the small-triangle path
  // tests its box against the block's depth, for every depth format and
  // pattern, and the frame still equals the reference's.
  std::uint64_t seed = 300;
  for (DepthFormat depth : {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU16}) {
    for (const SamplePattern& pattern : {SamplePattern::Center(), testing::FourSamples()}) {
      const scene::Scene s = OccludedScene(seed++, 12, 3000, false, 0.1);
      RenderOptions options;
      options.depth = depth;
      options.threads = 2;
      options.tile_px = 32;
      SCOPED_TRACE(std::string(ToString(depth)) + " samples " + std::to_string(pattern.count()));
      ExpectOcclusionChangesNothing(s, options, pattern);
      VisibilityBuffer vis;
      Stats stats;
      options.cull |= kCullOcclusion;
      RasterizeTiled(s, options, pattern, vis, stats);
      EXPECT_GT(stats.counts.at("blocks.direct_rejected_hiz"), 0);
    }
  }
}

TEST(RasterHiZ, OffWithoutTheDepthTest) {
  // Without the depth test every covered sample is written, so nothing may
  // be rejected by depth.
  const scene::Scene s = OccludedScene(9, 10, 800, false);
  RenderOptions options;
  options.depth_test = false;
  options.cull = kCullFrustum | kCullOcclusion;
  options.threads = 2;
  VisibilityBuffer reference, tiled;
  Stats reference_stats, tiled_stats;
  RasterizeReference(s, options, SamplePattern::Center(), reference, reference_stats);
  RasterizeTiled(s, options, SamplePattern::Center(), tiled, tiled_stats);
  testing::ExpectSameVisibility(reference, tiled);
  EXPECT_EQ(tiled_stats.counts.at("blocks.rejected_hiz"), 0);
}

}  // namespace
}  // namespace tessera::raster
