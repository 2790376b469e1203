// The tiled engine's kept frame memory (TiledWorkspace) and its clear on a
// tile's first visit: a workspace and a visibility buffer reused frame after
// frame, across every kind of change between frames (image size up and
// down, sample count, depth format, tile size, threads, occlusion cull, a
// frame that failed), must give exactly the reference's frame each time,
// including the samples of tiles no triangle touches, which still hold the
// previous frame's surfaces when the engine starts.
#include <bit>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "raster/raster.h"
#include "raster/test_oracle.h"

namespace tessera::raster {
namespace {

using testing::ErrorOf;

// n random triangles of size `size` in the view box of Camera90, centred on
// (cx, cy) within +-spread (view units at depth ~6).
scene::Scene Soup(std::uint64_t seed, int n, double size, int width, int height,
                  double spread = 1.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Scene s = testing::MakeScene(width, height, testing::Camera90());
  scene::Mesh m;
  for (int t = 0; t < n; ++t) {
    const glm::dvec3 c(u(rng) * 8 * spread, u(rng) * 5 * spread, -6 + 5.5 * u(rng));
    testing::AddTriangle(m, c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                         c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                         c + size * glm::dvec3(u(rng), u(rng), u(rng)));
  }
  testing::AddInstance(s, m, glm::dmat4(1.0));
  return s;
}

// One frame of a sequence: a scene with its options and pattern.
struct Step {
  scene::Scene scene;
  RenderOptions options;
  SamplePattern pattern;
};

Step MakeStep(scene::Scene s, SamplePattern pattern) {
  Step step;
  step.scene = std::move(s);
  step.pattern = std::move(pattern);
  return step;
}

// Renders `step` into the reused `tiled` buffer with `workspace` and compares
// it with a reference frame in a fresh buffer.
void ExpectStepMatches(const Step& step, TiledWorkspace& workspace, VisibilityBuffer& tiled) {
  VisibilityBuffer reference;
  Stats reference_stats, tiled_stats;
  RasterizeReference(step.scene, step.options, step.pattern, reference, reference_stats);
  RasterizeTiled(step.scene, step.options, step.pattern, tiled, tiled_stats, workspace);
  testing::ExpectSameVisibility(reference, tiled);
  EXPECT_EQ(tiled.width, reference.width);
  EXPECT_EQ(tiled.height, reference.height);
  EXPECT_EQ(tiled.depth_format, reference.depth_format);
  EXPECT_EQ(tiled_stats.counts.at("samples.written"),
            reference_stats.counts.at("samples.written"));
  EXPECT_EQ(tiled_stats.counts.at("triangles.rasterized"),
            reference_stats.counts.at("triangles.rasterized"));
}

TEST(RasterWorkspace, ReusedAcrossChangingFramesMatchesTheReference) {
  std::vector<Step> steps;
  {
    Step big = MakeStep(Soup(1, 30000, 0.6, 200, 120), testing::FourSamples());
    big.options.threads = 2;
    steps.push_back(big);  // several passes, every tile visited
  }
  {
    Step small = MakeStep(Soup(2, 600, 0.4, 72, 40), SamplePattern::Center());
    small.options.depth = DepthFormat::kU16;
    small.options.tile_px = 16;
    small.options.threads = 1;
    steps.push_back(small);  // smaller image, one sample, another format and tile size
  }
  {
    Step occluded = MakeStep(Soup(3, 8000, 1.5, 150, 90), *SamplePattern::Standard(8));
    occluded.options.cull |= kCullOcclusion;
    occluded.options.depth = DepthFormat::kF32;
    occluded.options.tile_px = 128;
    occluded.options.threads = 3;
    steps.push_back(occluded);  // hierarchical depth, 8 samples
  }
  {
    Step corner = MakeStep(Soup(4, 40, 0.2, 190, 110, 0.15), testing::FourSamples());
    corner.options.depth = DepthFormat::kU24;
    corner.options.tile_px = 32;
    steps.push_back(corner);  // few triangles near the centre: most tiles empty
  }
  {
    Step no_depth_test = MakeStep(Soup(5, 3000, 0.5, 64, 64), SamplePattern::Center());
    no_depth_test.options.depth_test = false;
    no_depth_test.options.cull = kCullFrustum;
    steps.push_back(no_depth_test);
  }
  steps.push_back(steps[0]);  // back to the first: bigger again
  TiledWorkspace workspace;
  VisibilityBuffer tiled;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    SCOPED_TRACE("frame " + std::to_string(i));
    ExpectStepMatches(steps[i], workspace, tiled);
  }
  EXPECT_GT(workspace.bytes(), 0u);
}

TEST(RasterWorkspace, TilesNoTriangleTouchesAreCleared) {
  // A frame covering every sample, then frames that leave most or all tiles
  // empty, into the same buffer: the untouched tiles must read as cleared
  // (clear depth, no hit, zero barycentrics), not as the previous frame.
  scene::Scene full = testing::MakeScene(96, 64, testing::Camera90());
  scene::Mesh quad;
  testing::AddTriangle(quad, {-9, -9, -3}, {9, -9, -3}, {9, 9, -3});
  testing::AddTriangle(quad, {-9, -9, -3}, {9, 9, -3}, {-9, 9, -3});
  testing::AddInstance(full, quad, glm::dmat4(1.0));
  scene::Scene one = testing::MakeScene(96, 64, testing::Camera90());
  scene::Mesh tiny;
  testing::AddTriangle(tiny, {-0.05, -0.05, -2}, {0.05, -0.05, -2}, {0, 0.05, -2});
  testing::AddInstance(one, tiny, glm::dmat4(1.0));
  scene::Scene none = testing::MakeScene(96, 64, testing::Camera90());
  scene::Scene behind = one;  // every triangle culled by the frustum
  behind.instances[0].model = glm::translate(glm::dmat4(1.0), glm::dvec3(0, 0, 10));
  TiledWorkspace workspace;
  VisibilityBuffer tiled;
  for (DepthFormat format : {DepthFormat::kF32Reversed, DepthFormat::kF32}) {
    for (const scene::Scene* s : {&full, &one, &full, &none, &full, &behind}) {
      Step step = MakeStep(*s, testing::FourSamples());
      step.options.depth = format;
      step.options.tile_px = 16;
      ExpectStepMatches(step, workspace, tiled);
    }
  }
  const float clear = ClearDepth(DepthFormat::kF32);
  for (std::size_t i = 0; i < tiled.num_samples(); ++i) {
    ASSERT_EQ(tiled.mesh_id[i], kNoHit) << i;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(tiled.depth[i]), std::bit_cast<std::uint32_t>(clear));
  }
}

TEST(RasterWorkspace, FrameAfterAFailedFrameMatchesTheReference) {
  TiledWorkspace workspace;
  VisibilityBuffer tiled;
  Step good = MakeStep(Soup(6, 20000, 0.5, 120, 80), testing::FourSamples());
  good.options.threads = 2;
  good.options.cull |= kCullOcclusion;
  ExpectStepMatches(good, workspace, tiled);
  // Errors found in setup, late in the frame (after some passes ran), and in
  // validation, before any pass.
  scene::Scene late = good.scene;
  late.meshes[0].x[3 * 19000] = std::numeric_limits<float>::infinity();
  scene::Scene early = good.scene;
  early.instances[0].mesh = 3;
  for (const scene::Scene* bad : {&late, &early}) {
    Stats stats;
    VisibilityBuffer reference;
    const std::string expected = ErrorOf([&] {
      RasterizeReference(*bad, good.options, good.pattern, reference, stats);
    });
    ASSERT_NE(expected, "no error");
    EXPECT_EQ(ErrorOf([&] {
                RasterizeTiled(*bad, good.options, good.pattern, tiled, stats, workspace);
              }),
              expected);
    ExpectStepMatches(good, workspace, tiled);
  }
}

TEST(RasterWorkspace, MovedWorkspaceKeepsWorking) {
  const Step step = MakeStep(Soup(7, 5000, 0.5, 100, 60), SamplePattern::Center());
  TiledWorkspace first;
  VisibilityBuffer tiled;
  ExpectStepMatches(step, first, tiled);
  TiledWorkspace second(std::move(first));
  ExpectStepMatches(step, second, tiled);
  first = std::move(second);
  ExpectStepMatches(step, first, tiled);
}

}  // namespace
}  // namespace tessera::raster
