// Binning of large triangles by tile rows: the merged replay order of every
// tile equals the order of one reference per touched tile (the plain
// counting sort, rebuilt here by brute force) for random spans on every grid
// shape; and the tiled engine equals its oracle, the scalar reference, bit
// for bit on scenes of large triangles (full-screen quads with depth ties,
// big overlapping soups, small and large mixed within a chunk and across
// passes) for every tile size, odd viewport edges, thread counts and SIMD
// targets; the bins.refs and bins.large counters count what was stored.
#include <algorithm>
#include <bit>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "raster/detail/bin.h"
#include "raster/raster.h"
#include "raster/test_oracle.h"

namespace tessera::raster {
namespace {

using detail::ChunkBins;
using detail::RasterTriangle;
using detail::TileBinReader;
using detail::TileGrid;
using testing::ExpectTiledMatches;
using testing::ReferenceFrame;

// Triangles with random pixel boxes inside the viewport (the binning reads
// nothing else): mostly small, some large, some full-screen, some empty.
std::vector<RasterTriangle> RandomBoxes(std::mt19937_64& rng, int n, int width, int height) {
  std::vector<RasterTriangle> out(n);
  std::uniform_int_distribution<int> kind(0, 9);
  for (RasterTriangle& t : out) {
    const int k = kind(rng);
    if (k == 0) continue;  // clamped away: px_min > px_max
    if (k == 1) {
      t.px_min = 0, t.px_max = width - 1, t.py_min = 0, t.py_max = height - 1;
      continue;
    }
    const int extent = k < 6 ? 12 : std::max(width, height);  // small or up to the screen
    std::uniform_int_distribution<int> x(0, width - 1), y(0, height - 1), e(0, extent);
    t.px_min = x(rng);
    t.py_min = y(rng);
    t.px_max = std::min(width - 1, t.px_min + e(rng));
    t.py_max = std::min(height - 1, t.py_min + e(rng));
  }
  return out;
}

// The bin of `tile` as one reference per touched tile would hold it.
std::vector<std::uint32_t> BruteForceBin(const TileGrid& g, const std::vector<RasterTriangle>& ts,
                                         int tile) {
  const int tx = tile % g.tiles_x, ty = tile / g.tiles_x;
  std::vector<std::uint32_t> bin;
  for (std::size_t i = 0; i < ts.size(); ++i) {
    const RasterTriangle& t = ts[i];
    if (t.px_min > t.px_max || t.py_min > t.py_max) continue;
    if (t.px_min / g.tile_px <= tx && tx <= t.px_max / g.tile_px && t.py_min / g.tile_px <= ty &&
        ty <= t.py_max / g.tile_px) {
      bin.push_back(static_cast<std::uint32_t>(i));
    }
  }
  return bin;
}

std::int64_t TilesTouched(const TileGrid& g, const RasterTriangle& t) {
  if (t.px_min > t.px_max || t.py_min > t.py_max) return 0;
  return static_cast<std::int64_t>(t.px_max / g.tile_px - t.px_min / g.tile_px + 1) *
         (t.py_max / g.tile_px - t.py_min / g.tile_px + 1);
}

TEST(RasterBins, MergedReplayOrderEqualsPerTileReferences) {
  std::mt19937_64 rng(31);
  ChunkBins bins;  // reused across grids, as a frame's passes reuse it
  int grids = 0;
  for (int tile_px : {8, 16, 24, 64, 200, 1024}) {
    for (const auto& [width, height] : {std::pair{203, 117}, std::pair{64, 64}, std::pair{1, 1},
                                       std::pair{1031, 9}, std::pair{17, 400}}) {
      SCOPED_TRACE("tile " + std::to_string(tile_px) + " viewport " + std::to_string(width) +
                   "x" + std::to_string(height));
      const TileGrid g = detail::MakeTileGrid(width, height, tile_px);
      const std::vector<RasterTriangle> ts = RandomBoxes(rng, 600, width, height);
      detail::BinTriangles(g, ts, bins);
      std::int64_t small_refs = 0, large = 0;
      for (const RasterTriangle& t : ts) {
        const std::int64_t touched = TilesTouched(g, t);
        const int columns = t.px_max / g.tile_px - t.px_min / g.tile_px + 1;
        if (touched > detail::kLargeTiles && columns * detail::kLargeRowShare >= g.tiles_x) {
          ++large;
        } else {
          small_refs += touched;
        }
      }
      EXPECT_EQ(static_cast<std::int64_t>(bins.refs.size()), small_refs);
      EXPECT_EQ(bins.num_large, large);
      // Every grid of more than kLargeTiles tiles has full-screen boxes.
      EXPECT_EQ(large > 0, g.num_tiles() > detail::kLargeTiles);
      std::uniform_int_distribution<std::size_t> capacity(1, 40);
      for (int tile = 0; tile < g.num_tiles(); ++tile) {
        const std::vector<std::uint32_t> expected = BruteForceBin(g, ts, tile);
        // In pieces of random sizes (the kernel reads pieces of 256).
        TileBinReader reader(bins, tile);
        EXPECT_EQ(reader.done(), expected.empty()) << "tile " << tile;
        std::vector<std::uint32_t> merged;
        if (reader.refs_only()) {
          merged.assign(reader.refs(), reader.refs() + reader.num_refs());
        } else {
          std::uint32_t piece[40];
          while (const std::size_t n = reader.Read(piece, capacity(rng))) {
            merged.insert(merged.end(), piece, piece + n);
          }
          EXPECT_TRUE(reader.done());
        }
        ASSERT_EQ(merged, expected) << "tile " << tile;
        std::vector<std::uint32_t> each;
        TileBinReader(bins, tile).ForEach([&](std::uint32_t i) { each.push_back(i); });
        ASSERT_EQ(each, expected) << "tile " << tile;
      }
      ++grids;
    }
  }
  EXPECT_EQ(grids, 30);
}

// The reference's frame at pixel centres, once per scene and option set that
// it depends on (not threads, tile_px or isa).
ReferenceFrame Reference(const scene::Scene& s, const RenderOptions& options) {
  return testing::RenderReference(s, options, SamplePattern::Center());
}

// Two triangles covering the view at depth z (a quad past every border).
void AddScreenQuad(scene::Mesh& m, double z) {
  // The 90° view's half height at depth z is -z; its half width is that
  // times the aspect ratio (below 4 here).
  const double h = -z * 1.5, w = -z * 6.0;
  testing::AddTriangle(m, {-w, -h, z}, {w, -h, z}, {w, h, z});
  testing::AddTriangle(m, {-w, -h, z}, {w, h, z}, {-w, h, z});
}

// Full-screen quads at a few depths, each twice (the second copy must lose
// every depth tie), in an order that is neither front to back nor back to
// front.
scene::Scene ScreenQuads(int width, int height) {
  scene::Scene s = testing::MakeScene(width, height, testing::Camera90());
  scene::Mesh m;
  for (double z : {-4.0, -2.0, -6.0, -2.0, -3.0, -4.0}) AddScreenQuad(m, z);
  testing::AddInstance(s, m, glm::dmat4(1.0));
  return s;
}

// n random triangles, a fraction `large` of them `big` world units across
// and the rest `small`, interleaved in one mesh so that small and large
// alternate within chunks; some cross the borders, the near or far plane.
scene::Scene MixedSoup(std::uint64_t seed, int n, double large, double big, double small,
                       int width, int height) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), p(0.0, 1.0);
  scene::Scene s = testing::MakeScene(width, height, testing::Camera90());
  scene::Mesh m;
  for (int t = 0; t < n; ++t) {
    const glm::dvec3 c(u(rng) * 5, u(rng) * 3, -5 + 4.5 * u(rng));
    const double size = p(rng) < large ? big : small;
    testing::AddTriangle(m, c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                         c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                         c + size * glm::dvec3(u(rng), u(rng), u(rng)));
  }
  testing::AddInstance(s, m, glm::dmat4(1.0));
  return s;
}

TEST(RasterBins, FullScreenQuadsMatchReferenceForEveryTileSizeAndThreadCount) {
  for (const auto& [width, height] : {std::pair{203, 117}, std::pair{64, 48}}) {
    const scene::Scene s = ScreenQuads(width, height);
    const ReferenceFrame oracle = Reference(s, RenderOptions{});
    EXPECT_EQ(oracle.stats.counts.at("triangles.rasterized"), 12);
    for (int tile : {8, 16, 24, 32, 40, 48, 56, 64, 72, 96, 128, 200, 256, 512, 1000, 1024}) {
      for (int threads : {1, 2, 7, 16}) {
        RenderOptions options;
        options.tile_px = tile;
        options.threads = threads;
        SCOPED_TRACE(std::to_string(width) + "x" + std::to_string(height) + " tile " +
                     std::to_string(tile) + " threads " + std::to_string(threads));
        const Stats stats = ExpectTiledMatches(s, options, oracle);
        // Every triangle's box is the whole view (every column): large
        // exactly when the grid has more than kLargeTiles tiles, else one
        // reference per tile.
        const TileGrid g = detail::MakeTileGrid(width, height, tile);
        const bool large = g.num_tiles() > detail::kLargeTiles;
        EXPECT_EQ(stats.counts.at("bins.large"), large ? 12 : 0);
        EXPECT_EQ(stats.counts.at("bins.refs"), large ? 0 : 12 * g.num_tiles());
      }
    }
  }
}

TEST(RasterBins, LargeSoupsMatchReferenceForEveryTileSizeAndThreadCount) {
  // A big overlapping soup (every triangle large at small tiles) and a mix
  // of small and large over more than one pass (a pass holds 16 MiB of
  // set-up records, about 60000 triangles).
  const scene::Scene big = MixedSoup(41, 3000, 1.0, 3.0, 3.0, 203, 117);
  const scene::Scene mixed = MixedSoup(42, 90000, 0.1, 4.0, 0.15, 211, 123);
  for (const scene::Scene* s : {&big, &mixed}) {
    const ReferenceFrame oracle = Reference(*s, RenderOptions{});
    for (int tile : {8, 16, 24, 64, 136, 1024}) {
      for (int threads : {1, 2, 7, 16}) {
        RenderOptions options;
        options.tile_px = tile;
        options.threads = threads;
        SCOPED_TRACE(std::string(s == &big ? "big" : "mixed") + " tile " + std::to_string(tile) +
                     " threads " + std::to_string(threads));
        const Stats stats = ExpectTiledMatches(*s, options, oracle);
        if (tile <= 24) {
          EXPECT_GT(stats.counts.at("bins.large"), 150);
        }
        if (tile == 1024) {
          EXPECT_EQ(stats.counts.at("bins.large"), 0);  // the view is one tile
        }
        if (s == &mixed && tile <= 64) {
          EXPECT_GT(stats.counts.at("bins.refs"), 60000);
        }
      }
    }
  }
}

TEST(RasterBins, EverySimdTargetMatchesTheReferenceOnLargeTriangles) {
  scene::Scene s = MixedSoup(43, 2000, 0.3, 3.0, 0.2, 150, 90);
  AddScreenQuad(s.meshes[0], -5.0);  // behind most, ahead of some
  int ran = 0;
  const std::vector<std::string> isas = testing::RunnableIsas();
  ASSERT_FALSE(isas.empty());
  EXPECT_EQ(isas.front(), "scalar");  // the portable target always runs
  for (const std::string& isa : isas) {
    for (DepthFormat depth : {DepthFormat::kF32Reversed, DepthFormat::kU24}) {
      for (std::uint32_t cull : {kCullNone, kCullOcclusion}) {
        RenderOptions options;
        options.isa = *ParseIsa(isa);
        options.depth = depth;
        options.cull = cull;
        options.tile_px = 16;
        options.threads = 2;
        SCOPED_TRACE(isa + " " + std::string(ToString(depth)) + " cull " +
                     std::to_string(cull));
        const Stats stats = ExpectTiledMatches(s, options, Reference(s, options));
        EXPECT_GT(stats.counts.at("bins.large"), 40);
        ++ran;
      }
    }
  }
  EXPECT_GE(ran, 4);  // at least the portable target
}

// The A-buffer replays the same bins: with large triangles binned by rows
// (small tiles) its fragments equal those of one tile holding the view,
// where nothing is large.
TEST(RasterBins, ABufferIsIdenticalWhenLargeTrianglesAreBinnedByRows) {
  scene::Scene s = MixedSoup(44, 1200, 0.3, 3.0, 0.2, 96, 64);
  const scene::Scene glass = MixedSoup(45, 600, 0.5, 3.0, 0.3, 96, 64);
  testing::AddInstance(s, glass.meshes[0], glm::dmat4(1.0));
  s.instances.back().material.opacity = 0.4f;
  RenderOptions options;
  options.method = Method::kABuffer;
  options.samples = 4;
  options.abuffer_budget = 64;
  options.threads = 2;
  const SamplePattern pattern = *SamplePattern::Standard(options.samples);
  auto render = [&](int tile, Stats& stats) {
    options.tile_px = tile;
    FragmentBuffer out;
    RasterizeABuffer(s, options, pattern, {&out, nullptr}, stats);
    return out;
  };
  Stats whole_stats;
  const FragmentBuffer whole = render(1024, whole_stats);
  ASSERT_GT(whole.fragments.size(), 1000u);
  for (int tile : {8, 24}) {
    SCOPED_TRACE("tile " + std::to_string(tile));
    Stats stats;
    const FragmentBuffer tiled = render(tile, stats);
    ASSERT_EQ(tiled.first, whole.first);
    ASSERT_EQ(tiled.approximated, whole.approximated);
    for (std::size_t i = 0; i < whole.fragments.size(); ++i) {
      const Fragment& a = whole.fragments[i];
      const Fragment& b = tiled.fragments[i];
      ASSERT_EQ(std::bit_cast<std::uint32_t>(a.depth), std::bit_cast<std::uint32_t>(b.depth)) << i;
      ASSERT_EQ(a.mesh_id, b.mesh_id) << i;
      ASSERT_EQ(a.prim_id, b.prim_id) << i;
      ASSERT_EQ(a.coverage, b.coverage) << i;
    }
    EXPECT_EQ(stats.counts.at("abuffer.fragments"), whole_stats.counts.at("abuffer.fragments"));
  }
}

}  // namespace
}  // namespace tessera::raster
