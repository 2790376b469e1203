// RenderOptions::depth_test == false: every covered sample is written in
// submission order, so the last triangle covering a sample owns it. Checked
// on two overlapping quads against the geometry, on random soups against
// the coverage counts (written samples = covering triangles, ownership =
// covered at all), and the reference and tiled engines against each other.
#include <bit>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "raster/raster.h"
#include "raster/test_oracle.h"

namespace tessera::raster {
namespace {

constexpr int kSize = 64;

// A quad facing the camera at view depth w covering NDC x in [x0, x1] and
// the full height (fov 90, aspect 1: NDC x = X / w).
scene::Mesh Quad(double w, double x0, double x1) {
  scene::Mesh m;
  const glm::dvec3 a(x0 * w, -2 * w, -w), b(x1 * w, -2 * w, -w);
  const glm::dvec3 c(x1 * w, 2 * w, -w), d(x0 * w, 2 * w, -w);
  testing::AddTriangle(m, a, b, c);
  testing::AddTriangle(m, a, c, d);
  return m;
}

// Near quad over NDC x [-1, 0.2] and far quad over [-0.2, 1], in `near_first` order.
scene::Scene TwoQuads(bool near_first) {
  scene::Scene s = testing::MakeScene(kSize, kSize, testing::Camera90());
  const scene::Mesh near_quad = Quad(2.0, -1.5, 0.2), far_quad = Quad(4.0, -0.2, 1.5);
  testing::AddInstance(s, near_first ? near_quad : far_quad, glm::dmat4(1.0));
  testing::AddInstance(s, near_first ? far_quad : near_quad, glm::dmat4(1.0));
  return s;
}

VisibilityBuffer Render(const scene::Scene& s, Engine engine, bool depth_test,
                        Stats* stats = nullptr) {
  RenderOptions options;
  options.depth_test = depth_test;
  options.threads = 2;
  options.tile_px = 32;
  VisibilityBuffer vis;
  Stats local;
  if (engine == Engine::kReference) {
    RasterizeReference(s, options, SamplePattern::Center(), vis, stats ? *stats : local);
  } else {
    RasterizeTiled(s, options, SamplePattern::Center(), vis, stats ? *stats : local);
  }
  return vis;
}


// Which quad the pixel centre at column x lies in: -1 none decided (within
// a margin of an edge), else bit 0 near quad, bit 1 far quad.
int Inside(int x) {
  const double ndc = 2.0 * (x + 0.5) / kSize - 1.0;
  if (std::abs(ndc - 0.2) < 0.05 || std::abs(ndc + 0.2) < 0.05) return -1;
  return (ndc < 0.2 ? 1 : 0) | (ndc > -0.2 ? 2 : 0);
}

TEST(RasterDepthTest, LaterQuadOverwritesOnlyWithoutTheDepthTest) {
  for (bool near_first : {true, false}) {
    const scene::Scene s = TwoQuads(near_first);
    const std::uint32_t near_id = near_first ? 0 : 1, far_id = near_first ? 1 : 0;
    const VisibilityBuffer tested = Render(s, Engine::kReference, true);
    const VisibilityBuffer untested = Render(s, Engine::kReference, false);
    const float near_depth = StoreDepth(DepthFormat::kF32Reversed,
                                        WindowDepth(DepthFormat::kF32Reversed, 0.5, 9.0, 2.0));
    const float far_depth = StoreDepth(DepthFormat::kF32Reversed,
                                       WindowDepth(DepthFormat::kF32Reversed, 0.5, 9.0, 4.0));
    int overlap = 0;
    for (int y = 0; y < kSize; ++y) {
      for (int x = 0; x < kSize; ++x) {
        const int in = Inside(x);
        if (in < 0) continue;
        const std::size_t i = tested.Index(x, y, 0);
        SCOPED_TRACE("pixel " + std::to_string(x) + "," + std::to_string(y));
        // With the test the nearer quad wins the overlap in either order;
        // without it the one submitted last does.
        const std::uint32_t expect_tested = (in & 1) ? near_id : far_id;
        const std::uint32_t expect_untested = in == 3 ? 1u : expect_tested;
        ASSERT_EQ(tested.mesh_id[i], expect_tested);
        ASSERT_EQ(untested.mesh_id[i], expect_untested);
        const float expect_depth = untested.mesh_id[i] == near_id ? near_depth : far_depth;
        EXPECT_NEAR(untested.depth[i], expect_depth, 1e-6);
        if (in != 3) {  // outside the overlap the two renders agree exactly
          EXPECT_EQ(tested.depth[i], untested.depth[i]);
          EXPECT_EQ(tested.prim_id[i], untested.prim_id[i]);
        }
        overlap += in == 3;
      }
    }
    EXPECT_GT(overlap, 6 * kSize);
    testing::ExpectSameVisibility(untested, Render(s, Engine::kTiled, false));
  }
}

TEST(RasterDepthTest, WritesEveryCoveredSampleOnRandomSoups) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Scene s = testing::MakeScene(90, 60, testing::Camera90());
  scene::Mesh m;
  for (int t = 0; t < 3000; ++t) {
    const glm::dvec3 c(u(rng) * 6, u(rng) * 4, -5 + 4.4 * u(rng));
    testing::AddTriangle(m, c + glm::dvec3(u(rng), u(rng), u(rng)),
                         c + glm::dvec3(u(rng), u(rng), u(rng)),
                         c + glm::dvec3(u(rng), u(rng), u(rng)));
  }
  testing::AddInstance(s, m, glm::dmat4(1.0));
  testing::AddInstance(s, m, glm::translate(glm::dmat4(1.0), glm::dvec3(0.3, 0.1, 0.0)));

  Stats stats;
  const VisibilityBuffer reference = Render(s, Engine::kReference, false, &stats);
  CoverageCounts counts;
  Stats count_stats;
  RenderOptions options;
  CountCoverage(s, options, SamplePattern::Center(), counts, count_stats);
  std::int64_t covering = 0;
  const float clear = ClearDepth(DepthFormat::kF32Reversed);
  for (std::size_t i = 0; i < reference.num_samples(); ++i) {
    const std::uint32_t n = counts.front[i] + counts.back[i];
    covering += n;
    // A covered sample holds a triangle; an uncovered one keeps the clear value.
    EXPECT_EQ(reference.prim_id[i] != kNoHit, n > 0) << "sample " << i;
    if (n == 0) {
      EXPECT_EQ(reference.depth[i], clear);
    }
  }
  EXPECT_EQ(stats.counts.at("samples.written"), covering);
  const VisibilityBuffer tested = Render(s, Engine::kReference, true);
  EXPECT_GT(covering, 0);

  // Without the test a sample belongs to the last covering triangle, so the
  // second instance owns every sample it covers, at least as many as with it.
  std::int64_t second_untested = 0, second_tested = 0;
  for (std::size_t i = 0; i < reference.num_samples(); ++i) {
    second_untested += reference.mesh_id[i] == 1 && reference.prim_id[i] != kNoHit;
    second_tested += tested.mesh_id[i] == 1 && tested.prim_id[i] != kNoHit;
  }
  EXPECT_GT(second_untested, second_tested);

  for (int threads : {1, 2, 7}) {
    for (int tile : {8, 32, 64}) {
      RenderOptions tiled_options;
      tiled_options.depth_test = false;
      tiled_options.threads = threads;
      tiled_options.tile_px = tile;
      for (const SamplePattern& pattern : {SamplePattern::Center(), testing::FourSamples()}) {
        VisibilityBuffer a, b;
        Stats sa, sb;
        RasterizeReference(s, tiled_options, pattern, a, sa);
        RasterizeTiled(s, tiled_options, pattern, b, sb);
        SCOPED_TRACE("threads " + std::to_string(threads) + " tile " + std::to_string(tile));
        testing::ExpectSameVisibility(a, b);
        EXPECT_EQ(sa.counts.at("samples.written"), sb.counts.at("samples.written"));
      }
    }
  }
}

}  // namespace
}  // namespace tessera::raster
