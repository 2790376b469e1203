// The z-buffer's compact records (detail/setup.h, CompactTriangle) against
// the full records they stand for: the tile kernel of every SIMD target this
// CPU runs, fed one chunk as full records and the same chunk compacted,
// writes the same samples and counts the same blocks, for every sample count
// and depth format, with some records forced onto the exact plane (the
// compact record then points to its full one, as for fast terms too large
// for fp32).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "raster/detail/bin.h"
#include "raster/detail/frame.h"
#include "raster/detail/setup.h"
#include "raster/detail/simd.h"
#include "raster/detail/tiled.h"
#include "raster/test_oracle.h"

namespace tessera::raster {
namespace {

using testing::Camera90;

// Triangles from pixel-sized to a third of the view, some partly off
// screen, at random depths.
scene::Mesh MixedTriangles(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Mesh m;
  for (int t = 0; t < n; ++t) {
    // A few wider than a small record holds (128 pixels at 8 sub-pixel bits).
    const double size = t % 97 == 0 ? 6.0 : t % 7 == 0 ? 1.0 : t % 3 == 0 ? 0.15 : 0.04;
    const glm::dvec3 c(u(rng) * 3.5, u(rng) * 2.2, -3.0 + 0.5 * u(rng));
    testing::AddTriangle(m, c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                         c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                         c + size * glm::dvec3(u(rng), u(rng), u(rng)));
  }
  return m;
}

struct TileRun {
  VisibilityBuffer out;
  detail::TileCounts counts;
};

// Every tile of the grid replays `chunk` through the kernel, in tile order.
TileRun RunTiles(const detail::TileKernel& kernel, const detail::SampleContext& context,
                 const detail::TileGrid& grid, const SamplePattern& pattern,
                 const detail::ChunkView& chunk) {
  TileRun run;
  run.out.Reset(grid.width, grid.height, pattern, context.format, false);
  const detail::TileTables tables = detail::MakeTileTables(context);
  for (int tile = 0; tile < grid.num_tiles(); ++tile) {
    detail::TileInput input;
    input.context = &context;
    input.tables = &tables;
    input.visibility = &run.out;
    input.tile = tile;
    input.x0 = tile % grid.tiles_x * grid.tile_px;
    input.y0 = tile / grid.tiles_x * grid.tile_px;
    input.x1 = std::min(input.x0 + grid.tile_px, grid.width) - 1;
    input.y1 = std::min(input.y0 + grid.tile_px, grid.height) - 1;
    input.viewport_height = grid.height;
    input.chunks = &chunk;
    input.num_chunks = 1;
    kernel.run(input, run.counts);
  }
  return run;
}

TEST(RasterCompact, TileKernelReadsCompactRecordsAsTheFullOnes) {
  std::mt19937_64 rng(5150);
  scene::Scene s = testing::MakeScene(160, 96, Camera90());
  const scene::Mesh mesh = MixedTriangles(rng, 900);
  const std::string where = "compact records";
  for (const std::string& isa : testing::RunnableIsas()) {
    for (const int samples : {1, 4, 16}) {
      for (const DepthFormat depth : {DepthFormat::kF32Reversed, DepthFormat::kU16}) {
        SCOPED_TRACE(isa + " samples " + std::to_string(samples) + " " +
                     std::string(ToString(depth)));
        RenderOptions options;
        options.isa = *ParseIsa(isa);
        options.depth = depth;
        options.precision = Precision::kFast;
        const SamplePattern pattern = *SamplePattern::Standard(samples);
        const detail::TileKernel kernel = detail::ChooseTileKernel(*ParseIsa(isa), where);
        detail::SetupContext setup = detail::MakeSetupContext(s, options, pattern);
        setup.target = kernel.target;
        const glm::dmat4 mvp = detail::ViewProjection(s, options);
        detail::SetupBatch full;
        detail::SetupTriangles(setup, {&mesh, nullptr, 0, mesh.num_triangles(), &where, &mvp},
                               full);
        // Every fifth record on the exact plane, as if its fast terms overflowed.
        for (std::size_t i = 0; i < full.triangles.size(); i += 5) {
          full.triangles[i].fast.finite = false;
        }
        detail::SetupBatch compact;
        compact.triangles = full.triangles;
        setup.compact = true;
        detail::CompactRecords(setup, 0, compact);
        // Full records under the wide ones that overflowed, wide ones under
        // their stubs, and small ones.
        ASSERT_GT(compact.triangles.size(), 0u);
        ASSERT_LT(compact.triangles.size(), compact.compact.size());
        ASSERT_LT(compact.compact.size() * 4, compact.small.size());

        const detail::TileGrid grid = detail::MakeTileGrid(s.width, s.height, 32);
        detail::ChunkBins full_bins, compact_bins;
        detail::BinTriangles(grid, full.triangles, full_bins);
        detail::BinTriangles(grid, setup.subpixel_bits, compact.small, compact.compact,
                             compact_bins);
        EXPECT_EQ(full_bins.refs.size(), compact_bins.refs.size());
        EXPECT_EQ(full_bins.num_large, compact_bins.num_large);

        const detail::SampleContext context{setup.width,     setup.subpixel_bits, depth,
                                            &setup.sample_x, &setup.sample_y,     true,
                                            Precision::kFast};
        const TileRun a =
            RunTiles(kernel, context, grid, pattern,
                     detail::ChunkView{full.triangles.data(), nullptr, nullptr, &full_bins, 0});
        const TileRun b =
            RunTiles(kernel, context, grid, pattern,
                     detail::ChunkView{compact.triangles.data(), compact.compact.data(),
                                       compact.small.data(), &compact_bins, 0});
        EXPECT_GT(a.counts.written, 0);
        EXPECT_EQ(a.counts.written, b.counts.written);
        EXPECT_EQ(a.counts.direct, b.counts.direct);
        EXPECT_EQ(a.counts.blocks_partial, b.counts.blocks_partial);
        EXPECT_EQ(a.counts.narrow, b.counts.narrow);
        EXPECT_GT(a.counts.narrow, 0);
        EXPECT_GT(a.counts.blocks_partial, 0);
        ASSERT_EQ(a.out.depth.size(), b.out.depth.size());
        EXPECT_EQ(
            std::memcmp(a.out.depth.data(), b.out.depth.data(), a.out.depth.size() * sizeof(float)),
            0);
        EXPECT_TRUE(a.out.mesh_id == b.out.mesh_id);
        EXPECT_TRUE(a.out.prim_id == b.out.prim_id);
      }
    }
  }
}

TEST(RasterCompact, SmallRecordsExpandAsTheirCompactOnes) {
  // Boxes clamped at the viewport's near edges (vertices left of and above
  // it, negative offsets) and far edges, at 4, 8 and 12 sub-pixel bits: a
  // small record rebuilds the edges, box, fast terms and 2A that its
  // compact record gives, field by field; those too wide get a stub.
  std::mt19937_64 rng(77);
  scene::Scene s = testing::MakeScene(160, 96, Camera90());
  const scene::Mesh mesh = MixedTriangles(rng, 1500);
  const std::string where = "small records";
  for (const int bits : {4, 8, 12}) {
    SCOPED_TRACE("bits " + std::to_string(bits));
    RenderOptions options;
    options.precision = Precision::kFast;
    options.subpixel_bits = bits;
    const SamplePattern pattern = SamplePattern::Center();
    detail::SetupContext setup = detail::MakeSetupContext(s, options, pattern);
    const glm::dmat4 mvp = detail::ViewProjection(s, options);
    detail::SetupBatch batch;
    detail::SetupTriangles(setup, {&mesh, nullptr, 0, mesh.num_triangles(), &where, &mvp}, batch);
    int small = 0, wide = 0, clamped = 0;
    for (const detail::RasterTriangle& t : batch.triangles) {
      if (t.px_min > t.px_max || t.py_min > t.py_max || !t.fast.finite) continue;
      const detail::CompactTriangle c = detail::MakeCompact(t);
      if (!detail::FitsSmallRecord(c, bits)) {
        ++wide;
        continue;
      }
      ++small;
      clamped += t.edges[0].x0 < 0 || t.edges[1].x0 < 0 || t.edges[2].x0 < 0 || t.edges[0].y0 < 0 ||
                 t.edges[1].y0 < 0 || t.edges[2].y0 < 0;
      detail::SmallRecord r;
      detail::FillSmallRecord(c, bits, r);
      ASSERT_FALSE(r.wide());
      detail::RasterTriangle from_small, from_compact;
      detail::ExpandSmall(r, bits, s.width, s.height, from_small);
      detail::ExpandCompact(c, from_compact);
      for (int e = 0; e < 3; ++e) {
        const detail::Edge &a = from_small.edges[e], &b = t.edges[e];
        EXPECT_EQ(a.x0, b.x0);
        EXPECT_EQ(a.y0, b.y0);
        EXPECT_EQ(a.dx, b.dx);
        EXPECT_EQ(a.dy, b.dy);
        EXPECT_EQ(a.bias, b.bias);
      }
      EXPECT_EQ(from_small.px_min, t.px_min);
      EXPECT_EQ(from_small.px_max, t.px_max);
      EXPECT_EQ(from_small.py_min, t.py_min);
      EXPECT_EQ(from_small.py_max, t.py_max);
      EXPECT_EQ(from_small.fast.z0, t.fast.z0);
      EXPECT_EQ(from_small.fast.dz1, t.fast.dz1);
      EXPECT_EQ(from_small.fast.dz2, t.fast.dz2);
      EXPECT_EQ(from_small.fast.twice_area, t.fast.twice_area);
      EXPECT_EQ(from_small.prim, t.prim);
      EXPECT_EQ(from_compact.fast.twice_area, t.fast.twice_area);
    }
    EXPECT_GT(small, 500);
    // At 12 bits a small record holds 7 pixels: few reach past an edge.
    if (bits <= 8) {
      EXPECT_GT(clamped, 0);
    }
    if (bits >= 8) {
      EXPECT_GT(wide, 0);
    }
  }
}

}  // namespace
}  // namespace tessera::raster
