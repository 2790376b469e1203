// The z-buffer's hierarchical depth tests (blocks of the descent, narrow
// boxes, and the int32 rows' nearest-depth test) never change the output:
// on random scenes of occluders in front of many smaller triangles (fixed
// seeds), the frame with them equals the frame without them and the
// reference's, bit for bit, for depth formats, contracts, SIMD targets,
// sample patterns, thread counts and tile sizes; and they do reject. The
// fast contract's per-triangle nearest depth bounds every covered sample
// of the scalar reference.
#include <gtest/gtest.h>

#include <bit>
#include <random>
#include <string>

#include "raster/detail/frame.h"
#include "raster/detail/setup.h"
#include "raster/detail/tile.h"
#include "raster/detail/tiled.h"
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

// Renders with and without the hierarchical depth (tiled) and the
// reference; returns what it rejected (blocks of the descent, narrow boxes
// and int32 row vectors).
std::int64_t ExpectHiZChangesNothing(const scene::Scene& s, RenderOptions options,
                                     const SamplePattern& pattern) {
  VisibilityBuffer reference, without, with;
  Stats reference_stats, without_stats, with_stats;
  RasterizeReference(s, options, pattern, reference, reference_stats);
  options.hierarchical_depth = false;
  RasterizeTiled(s, options, pattern, without, without_stats);
  options.hierarchical_depth = true;
  RasterizeTiled(s, options, pattern, with, with_stats);
  testing::ExpectSameVisibility(reference, without);
  testing::ExpectSameVisibility(without, with);
  EXPECT_EQ(with_stats.counts.at("samples.written"), reference_stats.counts.at("samples.written"));
  for (const char* key :
       {"blocks.rejected_hiz", "blocks.narrow_rejected_hiz", "blocks.rows32_behind"}) {
    EXPECT_EQ(without_stats.counts.at(key), 0) << key;
  }
  // A block the depth rejects is one the edges did not: the blocks that
  // reach the samples drop by exactly the rejected ones.
  const std::int64_t rejected = with_stats.counts.at("blocks.rejected_hiz");
  EXPECT_EQ(with_stats.counts.at("blocks.full") + with_stats.counts.at("blocks.partial") +
                rejected,
            without_stats.counts.at("blocks.full") + without_stats.counts.at("blocks.partial"));
  // Small and narrow boxes are classified before the depth tests, which
  // only skip some of them.
  EXPECT_EQ(with_stats.counts.at("blocks.direct"), without_stats.counts.at("blocks.direct"));
  EXPECT_EQ(with_stats.counts.at("blocks.narrow"), without_stats.counts.at("blocks.narrow"));
  EXPECT_EQ(with_stats.counts.at("blocks.rows32"), without_stats.counts.at("blocks.rows32"));
  EXPECT_LE(with_stats.counts.at("blocks.narrow_rejected_hiz"),
            with_stats.counts.at("blocks.narrow"));
  return rejected + with_stats.counts.at("blocks.narrow_rejected_hiz") +
         with_stats.counts.at("blocks.rows32_behind");
}

TEST(RasterHiZ, NeverChangesTheFrame) {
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
        const std::int64_t r = ExpectHiZChangesNothing(s, options, SamplePattern::Center());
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
        options.precision = Precision::kExact;
        SCOPED_TRACE("threads " + std::to_string(threads) + " tile " + std::to_string(tile) +
                     " samples " + std::to_string(pattern.count()));
        rejected += ExpectHiZChangesNothing(s, options, pattern);
        options.precision = Precision::kFast;
        SCOPED_TRACE("fast");
        rejected += ExpectHiZChangesNothing(s, options, pattern);
      }
    }
  }
  EXPECT_GT(rejected, 0);
}

TEST(RasterHiZ, EverySimdTargetRejectsBehindOccluders) {
  // Triangles of a few pixels behind large occluders: narrow boxes, which
  // the int32 rows (AVX2, AVX-512) test vector by vector and the int64 rows
  // (other targets) box by box; each target's frame equals the reference's.
  std::uint64_t seed = 300;
  for (const std::string& isa : testing::RunnableIsas()) {
    for (DepthFormat depth : {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU16}) {
      for (const SamplePattern& pattern : {SamplePattern::Center(), testing::FourSamples()}) {
        const scene::Scene s = OccludedScene(seed++, 12, 3000, false, 0.4);
        RenderOptions options;
        options.isa = *ParseIsa(isa);
        options.depth = depth;
        options.threads = 2;
        options.tile_px = 32;
        SCOPED_TRACE(isa + " " + std::string(ToString(depth)) + " samples " +
                     std::to_string(pattern.count()));
        EXPECT_GT(ExpectHiZChangesNothing(s, options, pattern), 0);
      }
    }
  }
}

TEST(RasterHiZ, OffWithoutTheDepthTest) {
  // Without the depth test every covered sample is written, so nothing may
  // be rejected by depth.
  const scene::Scene s = OccludedScene(9, 10, 800, false);
  RenderOptions options;
  options.depth_test = false;
  options.threads = 2;
  VisibilityBuffer reference, tiled;
  Stats reference_stats, tiled_stats;
  RasterizeReference(s, options, SamplePattern::Center(), reference, reference_stats);
  RasterizeTiled(s, options, SamplePattern::Center(), tiled, tiled_stats);
  testing::ExpectSameVisibility(reference, tiled);
  for (const char* key :
       {"blocks.rejected_hiz", "blocks.narrow_rejected_hiz", "blocks.rows32_behind"}) {
    EXPECT_EQ(tiled_stats.counts.at(key), 0) << key;
  }
}

// Triangles from pixel-sized to a third of the view, slivers, steep ones
// whose vertices span much of the depth range, and ones facing the camera
// (every sample within rounding of the vertices' depth, where a margin of
// the wrong sign or size would show).
scene::Mesh BoundTriangles(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Mesh m;
  for (int t = 0; t < n; ++t) {
    const glm::dvec3 c(u(rng) * 2.0, u(rng) * 1.5, -2.0 + u(rng));
    const double size = t % 5 == 0 ? 1.2 : 0.1;
    glm::dvec3 v[3];
    for (glm::dvec3& p : v) p = c + size * glm::dvec3(u(rng), u(rng), u(rng));
    if (t % 3 == 1) v[2] = v[1] + 1e-3 * glm::dvec3(u(rng), u(rng), 0.0);  // sliver
    if (t % 3 == 2) v[2].z = -0.15 - 20.0 * (u(rng) + 1.0);                // steep
    if (t % 4 == 3) v[0].z = v[1].z = v[2].z = c.z;                        // facing
    testing::AddTriangle(m, v[0], v[1], v[2]);
  }
  return m;
}

TEST(RasterHiZ, FastNearestDepthBoundsEveryCoveredSample) {
  std::mt19937_64 rng(4242);
  scene::Scene s = testing::MakeScene(64, 48, testing::Camera90());
  testing::AddInstance(s, BoundTriangles(rng, 1500), glm::dmat4(1.0));
  const SamplePattern pattern = testing::FourSamples();
  const std::string where = "bound";
  for (DepthFormat depth :
       {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU24, DepthFormat::kU16}) {
    SCOPED_TRACE(ToString(depth));
    RenderOptions options;
    options.depth = depth;
    options.precision = Precision::kFast;
    const detail::SetupContext context = detail::MakeSetupContext(s, options, pattern);
    const scene::Mesh& mesh = s.meshes[0];
    const glm::dmat4 mvp = detail::ViewProjection(s, options);  // identity model
    detail::SetupBatch batch;
    detail::SetupTriangles(context, {&mesh, nullptr, 0, mesh.num_triangles(), &where, &mvp}, batch);
    const detail::SampleContext sc{s.width,           context.subpixel_bits, depth,
                                   &context.sample_x, &context.sample_y,     false,
                                   Precision::kFast};
    std::int64_t samples = 0;
    for (const detail::RasterTriangle& t : batch.triangles) {
      if (!t.fast.finite) continue;
      VisibilityBuffer vis;
      vis.Reset(s.width, s.height, pattern, depth, false);
      detail::RasterizeTriangle(t, 0, sc, detail::SampleTargets{&vis, nullptr});
      const float nearest = detail::FastNearestDepth(t.fast, depth);
      for (std::size_t i = 0; i < vis.depth.size(); ++i) {
        if (vis.mesh_id[i] == kNoHit) continue;
        ++samples;
        EXPECT_FALSE(DepthCloser(depth, vis.depth[i], nearest)) << "prim " << t.prim;
      }
    }
    EXPECT_GT(samples, 50000);
  }
}

}  // namespace
}  // namespace tessera::raster
