// Large frames for the reference rasterizer: a million-triangle UV sphere at
// 1920x1080 (watertight at every sample, every triangle accounted for, and
// fast enough to serve as the oracle of other engines' tests).
#include <chrono>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "raster/raster.h"
#include "raster/test_oracle.h"

namespace tessera::raster {
namespace {

// UV sphere of radius 1 with 2·slices·(stacks - 1) triangles.
scene::Mesh BigSphere(int stacks, int slices) {
  scene::Mesh m;
  const auto vertex = [&m](double x, double y, double z) {
    m.x.push_back(static_cast<float>(x));
    m.y.push_back(static_cast<float>(y));
    m.z.push_back(static_cast<float>(z));
  };
  vertex(0, 1, 0);
  for (int i = 1; i < stacks; ++i) {
    const double theta = M_PI * i / stacks;
    for (int j = 0; j < slices; ++j) {
      const double phi = 2.0 * M_PI * j / slices;
      vertex(std::sin(theta) * std::cos(phi), std::cos(theta), -std::sin(theta) * std::sin(phi));
    }
  }
  vertex(0, -1, 0);
  const auto ring = [slices](int i, int j) {
    return static_cast<std::uint32_t>(1 + (i - 1) * slices + (j % slices));
  };
  const std::uint32_t south = static_cast<std::uint32_t>(m.x.size() - 1);
  for (int j = 0; j < slices; ++j) {
    m.indices.insert(m.indices.end(), {0u, ring(1, j), ring(1, j + 1)});
    m.indices.insert(m.indices.end(), {south, ring(stacks - 1, j + 1), ring(stacks - 1, j)});
    for (int i = 1; i + 1 < stacks; ++i) {
      m.indices.insert(m.indices.end(), {ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      m.indices.insert(m.indices.end(), {ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
  }
  return m;
}

TEST(RasterSlow, MillionTriangleSphereAt1080pIsWatertight) {
  scene::Scene s = testing::MakeScene(1920, 1080, scene::Camera{});  // canonical camera
  testing::AddInstance(s, BigSphere(501, 1000), glm::dmat4(1.0));
  const std::int64_t triangles = static_cast<std::int64_t>(s.meshes[0].num_triangles());
  ASSERT_EQ(triangles, 1000000);

  RenderOptions options;
  options.cull = kCullFrustum | kCullSmall;
  CoverageCounts counts;
  Stats coverage_stats;
  CountCoverage(s, options, SamplePattern::Center(), counts, coverage_stats);
  std::int64_t covered = 0;
  for (std::size_t i = 0; i < counts.front.size(); ++i) {
    ASSERT_EQ(counts.front[i], counts.back[i]) << "sample " << i;
    ASSERT_LE(counts.front[i], 1u) << "sample " << i;
    covered += counts.front[i];
  }
  EXPECT_GT(covered, 200000);

  options.cull = kCullFrustum | kCullBackface | kCullSmall;
  VisibilityBuffer vis;
  Stats stats;
  const auto start = std::chrono::steady_clock::now();
  RasterizeReference(s, options, SamplePattern::Center(), vis, stats);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("1M-triangle sphere at 1080p: %.2f s (vertex %.0f, front end %.0f, back end %.0f ms)\n",
              seconds, stats.timings_ms["raster.vertex"], stats.timings_ms["raster.frontend"],
              stats.timings_ms["raster.backend"]);
  EXPECT_EQ(stats.counts["triangles.input"], triangles);
  EXPECT_EQ(stats.counts["triangles.input"],
            stats.counts["triangles.culled.frustum"] + stats.counts["triangles.culled.backface"] +
                stats.counts["triangles.culled.zero_area"] +
                stats.counts["triangles.culled.small"] + stats.counts["triangles.rasterized"]);
  // With back faces culled, each covered sample is written exactly once.
  EXPECT_EQ(stats.counts["samples.written"], covered);
}

}  // namespace
}  // namespace tessera::raster
