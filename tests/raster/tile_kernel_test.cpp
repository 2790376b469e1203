// The tile kernel's paths against the scalar reference (their oracle), for
// every SIMD target this CPU runs and both precision contracts: the small-triangle path (boxes of at most
// 16 samples in lanes) on pixel-sized triangles for every sample count,
// sub-pixel precision and depth format, and on slivers that enter the
// viewport at a corner (small boxes, edge coefficients near the fixed-point
// limit); the block descent's row skipping on thin triangles; the int32 row
// kernel on both sides of the bound that selects it.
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
          options.isa = *ParseIsa(isa);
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
          // The small path ran (16 samples: only single-pixel boxes), in
          // int32 lanes where the fast contract, a float format and the
          // triangles' extent allow (at 16 bits a pixel is already too long).
          EXPECT_GT(stats.counts.at("blocks.direct"), 0);
          if (depth == DepthFormat::kF32Reversed && bits == 4) {
            EXPECT_EQ(stats.counts.at("blocks.direct32"), stats.counts.at("blocks.direct"));
          } else {
            EXPECT_EQ(stats.counts.at("blocks.direct32"), 0);
          }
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
      options.isa = *ParseIsa(isa);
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
      // Their edges are far too long for int32 lanes.
      EXPECT_EQ(stats.counts.at("blocks.direct32"), 0);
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
      options.isa = *ParseIsa(isa);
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

TEST(RasterTileKernel, Int32RowsMatchTheReferenceOnBothSidesOfTheirBound) {
  // Boxes 9 to 16 pixels wide: at 12 sub-pixel bits their edge values reach
  // about 2^31, so some fit the int32 row kernel and some take the int64
  // descent; at 8 bits all fit, at 16 none do. Every sample must match the
  // reference on every target either way.
  std::mt19937_64 rng(44);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Scene s = testing::MakeScene(160, 96, Camera90());
  scene::Mesh m;
  for (int t = 0; t < 600; ++t) {
    // One pixel is about 0.06 units at depth 3; edges of 0.5 to 1 units.
    const glm::dvec3 c(u(rng) * 4.5, u(rng) * 2.6, -3.0 + 0.3 * u(rng));
    const double size = 0.75 + 0.25 * u(rng);
    testing::AddTriangle(m, c + size * glm::dvec3(-0.5, -0.4 + 0.1 * u(rng), 0.2 * u(rng)),
                         c + size * glm::dvec3(0.5 + 0.1 * u(rng), -0.4, 0.2 * u(rng)),
                         c + size * glm::dvec3(0.1 * u(rng), 0.5, 0.2 * u(rng)));
  }
  // And triangles whose vertices snap onto pixel centres (at z = -3, x_s =
  // 16x + 80 and y_s = 48 - 16y), so that samples lie exactly on their
  // edges and the top-left rule decides them.
  for (int t = 0; t < 300; ++t) {
    const auto centre = [&](int i, int j) {
      return glm::dvec3((i - 79.5) / 16.0, (47.5 - j) / 16.0, -3.0);
    };
    const int i = static_cast<int>(rng() % 140), j = static_cast<int>(rng() % 80);
    const int w = 8 + static_cast<int>(rng() % 8), h = 2 + static_cast<int>(rng() % 14);
    testing::AddTriangle(m, centre(i, j), centre(i + w, j + static_cast<int>(rng() % 3)),
                         centre(i + static_cast<int>(rng() % (w + 1)), j + h));
  }
  testing::AddInstance(s, m, glm::dmat4(1.0));
  for (const std::string& isa : testing::RunnableIsas()) {
    for (int bits : {8, 12, 16}) {
      for (int samples : {1, 4}) {
        for (DepthFormat depth : {DepthFormat::kF32Reversed, DepthFormat::kF32}) {
          RenderOptions options;
          options.isa = *ParseIsa(isa);
          options.subpixel_bits = bits;
          options.depth = depth;
          options.cull = kCullNone;
          options.threads = 2;
          options.precision = Precision::kFast;
          SCOPED_TRACE(isa + " bits " + std::to_string(bits) + " samples " +
                       std::to_string(samples) + " " + std::string(ToString(depth)));
          const Stats stats = ExpectTiledMatches(s, options, *SamplePattern::Standard(samples));
          if (isa != "avx2" && isa != "avx512") continue;  // the kernel needs masked stores
          const std::int64_t rows32 = stats.counts.at("blocks.rows32");
          if (bits == 8) {
            EXPECT_GT(rows32, 0);
          } else if (bits == 12) {
            EXPECT_GT(rows32, 0);
            EXPECT_GT(stats.counts.at("blocks.partial"), 0);  // wide boxes that did not fit
          } else {
            EXPECT_EQ(rows32, 0);
          }
        }
      }
    }
  }
}

}  // namespace
}  // namespace tessera::raster
