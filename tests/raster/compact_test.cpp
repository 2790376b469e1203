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
    const double size = t % 7 == 0 ? 1.0 : t % 3 == 0 ? 0.15 : 0.04;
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
        options.isa = isa;
        options.depth = depth;
        options.precision = Precision::kFast;
        const SamplePattern pattern = *SamplePattern::Standard(samples);
        const detail::TileKernel kernel = detail::ChooseTileKernel(isa, where);
        detail::SetupContext setup = detail::MakeSetupContext(s, options, pattern);
        setup.target = kernel.target;
        const glm::dmat4 mvp = detail::ViewProjection(s, options);
        detail::SetupBatch full;
        detail::SetupTriangles(setup, {&mesh, nullptr, 0, mesh.num_triangles(), &where, &mvp},
                               full);
        // Every fifth record on the exact plane, as if its fast terms overflowed.
        for (std::size_t i = 0; i < full.triangles.size(); i += 5) {
          full.triangles[i].fast.finite = false;
          full.triangles[i].fast.bound = 0.0;
        }
        detail::SetupBatch compact;
        compact.triangles = full.triangles;
        setup.compact = true;
        detail::CompactRecords(setup, 0, compact);
        ASSERT_GT(compact.triangles.size(), 0u);
        ASSERT_LT(compact.triangles.size(), compact.compact.size());

        const detail::TileGrid grid = detail::MakeTileGrid(s.width, s.height, 32);
        detail::ChunkBins full_bins, compact_bins;
        detail::BinTriangles(grid, full.triangles, full_bins);
        detail::BinTriangles(grid, compact.compact, compact_bins);
        EXPECT_EQ(full_bins.refs.size(), compact_bins.refs.size());
        EXPECT_EQ(full_bins.num_large, compact_bins.num_large);

        const detail::SampleContext context{setup.width,     setup.subpixel_bits, depth,
                                            &setup.sample_x, &setup.sample_y,     true,
                                            Precision::kFast};
        const TileRun a =
            RunTiles(kernel, context, grid, pattern,
                     detail::ChunkView{full.triangles.data(), nullptr, &full_bins, 0});
        const TileRun b = RunTiles(
            kernel, context, grid, pattern,
            detail::ChunkView{compact.triangles.data(), compact.compact.data(), &compact_bins, 0});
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

}  // namespace
}  // namespace tessera::raster
