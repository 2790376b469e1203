// The tile kernel's paths against the scalar reference (their oracle), for
// every SIMD target this CPU runs and both precision contracts: the small-triangle path (boxes of at most
// 16 samples in lanes) on pixel-sized triangles for every sample count,
// sub-pixel precision and depth format, and on slivers that enter the
// viewport at a corner (small boxes, edge coefficients near the fixed-point
// limit); the block descent's row skipping on thin triangles.
#include <bit>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "raster/raster.h"
#include "raster/test_oracle.h"

namespace tessera::raster {
namespace {

using testing::Camera90;
using testing::ExpectTiledMatches;

// n triangles of about `size` world units (at depth 3 one pixel of a
// 100-pixel-wide view is 0.06) at random depths, overlapping each other.
scene::Mesh RandomTriangles(std::mt19937_64& rng, int n, double size) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Mesh m;
  for (int t = 0; t < n; ++t) {
    const glm::dvec3 c(u(rng) * 3.2, u(rng) * 2.0, -3.0 + 0.5 * u(rng));
    testing::AddTriangle(m, c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                         c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                         c + size * glm::dvec3(u(rng), u(rng), u(rng)));
  }
  return m;
}

TEST(RasterTileKernel, SmallTrianglePathMatchesTheReferenceOnEveryIsa) {
  std::mt19937_64 rng(41);
  scene::Scene s = testing::MakeScene(100, 60, Camera90());
  testing::AddInstance(s, RandomTriangles(rng, 1500, 0.05), glm::dmat4(1.0));
  testing::AddInstance(s, RandomTriangles(rng, 500, 0.12), glm::dmat4(1.0));
  const std::vector<std::string> isas = testing::RunnableIsas();
  ASSERT_FALSE(isas.empty());
  for (const std::string& isa : isas) {
    for (int samples : {1, 2, 4, 8, 16}) {
      for (int bits : {4, 16}) {
        for (DepthFormat depth : {DepthFormat::kF32Reversed, DepthFormat::kU24}) {
          RenderOptions options;
          options.isa = isa;
          options.subpixel_bits = bits;
          options.depth = depth;
          options.threads = 2;
          options.tile_px = 32;
          SCOPED_TRACE(isa + " samples " + std::to_string(samples) + " bits " +
                       std::to_string(bits) + " " + std::string(ToString(depth)));
          Stats stats;
          for (Precision precision : {Precision::kExact, Precision::kFast}) {
            options.precision = precision;
            SCOPED_TRACE(std::string(ToString(precision)));
            stats = ExpectTiledMatches(s, options, *SamplePattern::Standard(samples));
          }
          // The small path ran (16 samples: only single-pixel boxes).
          EXPECT_GT(stats.counts.at("blocks.direct"), 0);
        }
      }
    }
  }
}

TEST(RasterTileKernel, CornerSliversWithLargeEdgesMatchTheReference) {
  // Long slivers whose far vertices lie way off screen and whose near corner
  // enters the viewport by a pixel or two: the box within the viewport is
  // small while the edges' dx, dy are as large as the guard band allows.
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  scene::Scene s = testing::MakeScene(64, 48, Camera90());
  scene::Mesh m;
  for (int t = 0; t < 400; ++t) {
    // A corner of the view at depth 3 is at (±4, ±3) (90° vertical fov, 4:3).
    const double sx = t % 2 == 0 ? 1.0 : -1.0, sy = (t / 2) % 2 == 0 ? 1.0 : -1.0;
    const glm::dvec3 tip(sx * (4.0 - 0.15 * u(rng)), sy * (3.0 - 0.15 * u(rng)), -3.0);
    const double far = 50.0 + 5000.0 * u(rng);
    testing::AddTriangle(m, tip, tip + glm::dvec3(sx * far, sy * far * (0.5 + u(rng)), 0.0),
                         tip + glm::dvec3(sx * far * (0.5 + u(rng)), sy * far, -u(rng)));
  }
  testing::AddInstance(s, m, glm::dmat4(1.0));
  for (const std::string& isa : testing::RunnableIsas()) {
    for (int bits : {8, 16}) {
      RenderOptions options;
      options.isa = isa;
      options.subpixel_bits = bits;
      options.cull = kCullNone;
      options.threads = 2;
      options.tile_px = 16;
      SCOPED_TRACE(isa + " bits " + std::to_string(bits));
      Stats stats;
      for (Precision precision : {Precision::kExact, Precision::kFast}) {
        options.precision = precision;
        SCOPED_TRACE(std::string(ToString(precision)));
        stats = ExpectTiledMatches(s, options, testing::FourSamples());
      }
      EXPECT_GT(stats.counts.at("blocks.direct"), 0);
      EXPECT_GT(stats.counts.at("samples.written"), 0);
    }
  }
}

TEST(RasterTileKernel, ThinTrianglesSkipRowsExactly) {
  // Thin diagonal triangles cross many blocks that their boxes touch but
  // whose rows they mostly miss: rows are skipped on the edges' row maxima,
  // and every sample still matches the reference.
  std::mt19937_64 rng(43);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Scene s = testing::MakeScene(120, 80, Camera90());
  scene::Mesh m;
  for (int t = 0; t < 300; ++t) {
    const glm::dvec3 a(u(rng) * 4.0, u(rng) * 3.0, -3.0 + 0.5 * u(rng));
    const glm::dvec3 d(u(rng) * 2.0, u(rng) * 2.0, 0.3 * u(rng));
    const glm::dvec3 w(0.03 * u(rng), 0.03 * u(rng), 0.0);
    testing::AddTriangle(m, a, a + d, a + d + w);
  }
  testing::AddInstance(s, m, glm::dmat4(1.0));
  for (const std::string& isa : testing::RunnableIsas()) {
    for (const SamplePattern& pattern : {SamplePattern::Center(), *SamplePattern::Standard(8)}) {
      RenderOptions options;
      options.isa = isa;
      options.cull = kCullNone;
      options.threads = 2;
      SCOPED_TRACE(isa + " samples " + std::to_string(pattern.count()));
      Stats stats;
      for (Precision precision : {Precision::kExact, Precision::kFast}) {
        options.precision = precision;
        SCOPED_TRACE(std::string(ToString(precision)));
        stats = ExpectTiledMatches(s, options, pattern);
      }
      EXPECT_GT(stats.counts.at("blocks.partial"), 0);
    }
  }
}

}  // namespace
}  // namespace tessera::raster
