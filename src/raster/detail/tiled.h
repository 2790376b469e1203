// The tile stage of the tiled engine: one tile's bins replayed in submission
// order against the tile's samples, with a descent per 8x8 block (trivial
// reject / trivial accept from the edge functions at the block's corners)
// and the reference's per-sample arithmetic in SIMD lanes (simd.cpp).
#pragma once

#include <cstdint>
#include <vector>

#include "core/core.h"
#include "raster/detail/setup.h"
#include "raster/detail/tile.h"

namespace tessera::raster::detail {

/// Pixels per side of a block of the coverage descent.
inline constexpr int kBlockPx = 8;

/// One bin entry as the tile stage sees it.
struct TileTriangle {
  const RasterTriangle* triangle = nullptr;
  std::uint32_t mesh_id = 0;
};

/// One tile's work: its pixel rectangle (inclusive, inside the viewport) and
/// its triangles in submission order.
struct TileInput {
  const SampleContext* context = nullptr;
  VisibilityBuffer* visibility = nullptr;
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  const TileTriangle* triangles = nullptr;
  std::size_t num_triangles = 0;
};

/// What a tile did: samples written and blocks by outcome of the descent.
struct TileCounts {
  std::int64_t written = 0;
  std::int64_t blocks_rejected = 0;  ///< outside an edge: no sample tested
  std::int64_t blocks_full = 0;      ///< inside all edges: no edge test per sample
  std::int64_t blocks_partial = 0;   ///< edges tested per sample
};

/// Per-triangle constants of the block descent (exact, int64).
struct BlockClass {
  bool reject = false;  ///< some edge is negative (with bias) at every sample
  bool full = false;    ///< every edge is non-negative (with bias) at every sample
};

/// Classifies the samples of pixels [bx0, bx1] x [by0, by1] against the
/// triangle. The edge functions are affine, so their extremes over the box
/// of sample positions lie at its corners; every corner is inside the
/// viewport, hence in the fixed-point range, so the values are exact.
BlockClass ClassifyBlock(const RasterTriangle& t, const SampleContext& context, int bx0, int bx1,
                         int by0, int by1);

}  // namespace tessera::raster::detail
