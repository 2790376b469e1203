// The tiled engine against its oracle, the scalar reference: identical
// visibility buffers (depth, ids, barycentrics, bit for bit) and identical
// triangle counters for every thread count, tile size, depth format,
// sub-pixel precision, cull set, front face and sample pattern, on random
// soups and on the canonical scenes; and the same errors for bad input.
#include <bit>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "raster/raster.h"
#include "raster/test_oracle.h"

namespace tessera::raster {
namespace {

using testing::ErrorOf;
using testing::ExpectTiledMatches;

const std::filesystem::path kScenes = std::filesystem::path(TESSERA_SOURCE_DIR) / "scenes";

// n random triangles of size `size` around the view, some crossing its
// borders, the near or the far plane, split over `instances` instances.
scene::Scene RandomSoup(std::uint64_t seed, int n, double size, int width, int height,
                        int instances = 1) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Scene s = testing::MakeScene(width, height, testing::Camera90());
  for (int i = 0; i < instances; ++i) {
    scene::Mesh m;
    for (int t = 0; t < n / instances; ++t) {
      const glm::dvec3 c(u(rng) * 8, u(rng) * 5, -6 + 5.5 * u(rng));
      testing::AddTriangle(m, c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                           c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                           c + size * glm::dvec3(u(rng), u(rng), u(rng)));
    }
    testing::AddInstance(s, m, glm::dmat4(1.0));
  }
  return s;
}

TEST(RasterTiled, MatchesReferenceForEveryThreadCountAndTileSize) {
  // 9000 triangles in 3 instances: several chunks per instance.
  const scene::Scene s = RandomSoup(21, 9000, 0.6, 150, 90, 3);
  for (int threads : {1, 2, 3, 8, 16}) {
    for (int tile : {16, 32, 64, 128}) {
      RenderOptions options;
      options.threads = threads;
      options.tile_px = tile;
      SCOPED_TRACE("threads " + std::to_string(threads) + " tile " + std::to_string(tile));
      options.precision = Precision::kFast;
      const Stats fast = ExpectTiledMatches(s, options, SamplePattern::Center());
      // Every path of the tile stage ran: small boxes, narrow ones, the descent.
      EXPECT_GT(fast.counts.at("blocks.direct"), 0);
      EXPECT_GT(fast.counts.at("blocks.narrow"), 0);
      options.precision = Precision::kExact;
      const Stats stats = ExpectTiledMatches(s, options, SamplePattern::Center());
      EXPECT_EQ(stats.counts.at("threads"), threads);
      EXPECT_GT(stats.counts.at("blocks.partial"), 0);
      EXPECT_GT(stats.counts.at("blocks.full"), 0);
      EXPECT_GT(stats.counts.at("blocks.rejected"), 0);
      for (const char* key : {"raster.vertex", "raster.frontend", "raster.bin", "raster.backend", "raster.other"}) {
        EXPECT_EQ(stats.timings_ms.count(key), 1u) << key;
      }
    }
  }
}

TEST(RasterTiled, MatchesReferenceForEveryDepthFormatAndPrecision) {
  const scene::Scene s = RandomSoup(22, 600, 2.0, 72, 40);
  for (DepthFormat depth :
       {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU24, DepthFormat::kU16}) {
    for (int bits : {4, 8, 12, 16}) {
      for (Precision precision : {Precision::kExact, Precision::kFast}) {
        RenderOptions options;
        options.depth = depth;
        options.precision = precision;
        options.subpixel_bits = bits;
        options.tile_px = 32;
        options.threads = 2;
        SCOPED_TRACE(std::string(ToString(depth)) + " " + std::string(ToString(precision)) +
                     " bits " + std::to_string(bits));
        ExpectTiledMatches(s, options, testing::FourSamples());
      }
    }
  }
}

TEST(RasterTiled, MatchesReferenceForCullSetsFacesAndPatterns) {
  const scene::Scene s = RandomSoup(23, 600, 2.0, 72, 40, 2);
  const SamplePattern corner{{glm::dvec2(0.0, 0.0)}};
  const SamplePattern eight{{{0.0625, 0.5625}, {0.4375, 0.0625}, {0.9375, 0.3125},
                             {0.6875, 0.9375}, {0.1875, 0.3125}, {0.5625, 0.6875},
                             {0.3125, 0.8125}, {0.8125, 0.1875}}};
  for (std::uint32_t cull : {std::uint32_t{kCullNone}, std::uint32_t{kCullFrustum},
                             std::uint32_t{kCullFrustum | kCullBackface | kCullSmall},
                             std::uint32_t{kCullBackface | kCullSmall}}) {
    for (FrontFace face : {FrontFace::kCcw, FrontFace::kCw}) {
      for (const SamplePattern* pattern : {&corner, &eight}) {
        RenderOptions options;
        options.cull = cull;
        options.front_face = face;
        options.tile_px = 32;
        options.threads = 7;
        SCOPED_TRACE(CullToString(cull) + " samples " + std::to_string(pattern->count()));
        ExpectTiledMatches(s, options, *pattern);
      }
    }
  }
}

TEST(RasterTiled, MatchesReferenceOnCanonicalScenesAtSmallSize) {
  for (const char* name : {"cube", "coplanar", "near_crossing", "guard_band", "slivers",
                           "near_far_1e9", "far_offset"}) {
    Stats load_stats;
    scene::Scene s = scene::LoadScene(kScenes / (std::string(name) + ".json"), {}, load_stats);
    s.width = 96;
    s.height = 54;
    RenderOptions options;
    options.threads = 2;
    options.tile_px = 32;
    SCOPED_TRACE(name);
    ExpectTiledMatches(s, options, SamplePattern::Center());
  }
}

TEST(RasterTiled, EverySimdTargetMatchesTheReference) {
  // Every target this CPU runs, each forced by name; four samples per pixel
  // and both a float and an integer depth format.
  const scene::Scene s = RandomSoup(27, 1500, 1.0, 100, 60, 2);
  int ran = 0;
  for (const char* isa : {"scalar", "sse4", "avx2", "avx512", "auto"}) {
    for (DepthFormat depth : {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU16}) {
      RenderOptions options;
      options.isa = *ParseIsa(isa);
      options.depth = depth;
      options.threads = 2;
      VisibilityBuffer probe;
      Stats probe_stats;
      try {
        RasterizeTiled(testing::MakeScene(8, 8, s.camera), options, SamplePattern::Center(),
                       probe, probe_stats);
      } catch (const Error& e) {
        // Only a wide target may be missing; the portable one always exists.
        EXPECT_NE(std::string(isa), "scalar") << e.what();
        EXPECT_NE(std::string(e.what()).find("not supported"), std::string::npos) << e.what();
        continue;  // this CPU lacks the target
      }
      SCOPED_TRACE(std::string(isa) + " " + std::string(ToString(depth)));
      for (const SamplePattern& pattern : {SamplePattern::Center(), testing::FourSamples()}) {
        for (Precision precision : {Precision::kExact, Precision::kFast}) {
          options.precision = precision;
          const Stats stats = ExpectTiledMatches(s, options, pattern);
          EXPECT_EQ(stats.info.at("isa"), probe_stats.info.at("isa"));
          // The name that ran is the one asked for (auto: one of the four).
          if (std::string(isa) != "auto") {
            EXPECT_EQ(stats.info.at("isa"), isa);
          }
          EXPECT_TRUE(ParseIsa(stats.info.at("isa")).has_value());
          EXPECT_EQ(stats.info.at("precision"), ToString(precision));
        }
      }
      ++ran;
    }
  }
  EXPECT_GE(ran, 3 * 2);  // at least scalar (EMU128 or SCALAR) and auto
  // Names in and out are the same set.
  for (const char* name : {"auto", "scalar", "sse4", "avx2", "avx512"}) {
    ASSERT_TRUE(ParseIsa(name).has_value()) << name;
    EXPECT_EQ(ToString(*ParseIsa(name)), name);
  }
  EXPECT_FALSE(ParseIsa("mmx").has_value());
  EXPECT_FALSE(ParseIsa("AVX3").has_value());
}

// A soup whose vertex ids are permuted: no chunk's index window is local,
// so under the fast contract the frame's vertex pass transforms the mesh
// once (vertices.pass), and the frame must still be the reference's.
TEST(RasterTiled, VertexPassMatchesReference) {
  scene::Scene s = RandomSoup(31, 9000, 0.6, 150, 90);
  std::mt19937_64 rng(5);
  s.meshes[0] = testing::ShuffleVertices(s.meshes[0], rng);
  const scene::Mesh& mesh = s.meshes[0];
  for (int threads : {1, 2, 3}) {
    for (int tile : {16, 64}) {
      SCOPED_TRACE("threads " + std::to_string(threads) + " tile " + std::to_string(tile));
      RenderOptions options;
      options.threads = threads;
      options.tile_px = tile;
      options.cull = kCullFrustum | kCullBackface;
      const Stats fast = ExpectTiledMatches(s, options, SamplePattern::Center());
      EXPECT_EQ(fast.counts.at("vertices.pass"), static_cast<std::int64_t>(mesh.num_vertices()));
      options.precision = Precision::kExact;
      const Stats exact = ExpectTiledMatches(s, options, SamplePattern::Center());
      EXPECT_EQ(exact.counts.at("vertices.pass"), 0);
    }
  }
  // In index order, the chunks' windows serve instead.
  RenderOptions options;
  const Stats ordered =
      ExpectTiledMatches(RandomSoup(31, 9000, 0.6, 150, 90), options, SamplePattern::Center());
  EXPECT_EQ(ordered.counts.at("vertices.pass"), 0);
}

TEST(RasterTiled, ManyPassesKeepSubmissionOrder) {
  // More triangles than one pass holds, all in one small region, so that a
  // tile replays triangles of several passes and depth ties cross passes:
  // two identical copies of the soup, the later must never win a tie.
  scene::Scene s = RandomSoup(24, 70000, 0.3, 48, 32);
  testing::AddInstance(s, s.meshes[0], glm::dmat4(1.0));
  RenderOptions options;
  options.threads = 2;
  const Stats stats = ExpectTiledMatches(s, options, SamplePattern::Center());
  EXPECT_GT(stats.counts.at("samples.written"), 0);
}

TEST(RasterTiled, RejectsBadInputLikeTheReference) {
  scene::Scene s = RandomSoup(25, 300, 1.0, 64, 48, 3);
  s.meshes[1].indices[3 * 7 + 1] = 99999;  // out of range in instance 1
  s.instances[2].mesh = 17;                // instance 2 has no mesh: reported second
  s.meshes[0].x[5] = std::numeric_limits<float>::quiet_NaN();
  std::vector<scene::Scene> scenes(3, s);
  scenes[1].meshes[0].x[5] = 0.0f;  // first error now in instance 1
  scenes[2] = scenes[1];
  scenes[2].meshes[1].indices[3 * 7 + 1] = 0;  // now only the missing mesh
  for (const scene::Scene& bad : scenes) {
    VisibilityBuffer vis;
    Stats stats;
    const std::string expected = ErrorOf(
        [&] { RasterizeReference(bad, RenderOptions{}, SamplePattern::Center(), vis, stats); });
    ASSERT_NE(expected, "no error");
    RenderOptions options;
    options.threads = 7;
    EXPECT_EQ(ErrorOf([&] { RasterizeTiled(bad, options, SamplePattern::Center(), vis, stats); }),
              expected);
  }
  for (int tile : {0, 12, -8, 2048}) {
    RenderOptions options;
    options.tile_px = tile;
    VisibilityBuffer vis;
    Stats stats;
    EXPECT_NE(ErrorOf([&] { RasterizeTiled(scenes[0], options, SamplePattern::Center(), vis,
                                           stats); }).find("tile size"),
              std::string::npos);
  }
}

TEST(RasterTiled, TwoRenderersInOneProcessAgree) {
  const scene::Scene s = RandomSoup(26, 2000, 0.8, 80, 48);
  RenderOptions one, two;
  one.threads = 1;
  two.threads = 2;
  two.tile_px = 128;
  VisibilityBuffer a, b;
  Stats sa, sb;
  std::thread other([&] { RasterizeTiled(s, one, testing::FourSamples(), a, sa); });
  RasterizeTiled(s, two, testing::FourSamples(), b, sb);
  other.join();
  testing::ExpectSameVisibility(a, b);
  EXPECT_EQ(sa.counts.at("samples.written"), sb.counts.at("samples.written"));
}

}  // namespace
}  // namespace tessera::raster
