// Binning: the tile grid of a frame and, per chunk of submitted triangles,
// each tile's bin (the chunk's triangles whose bounding box touches the tile,
// in submission order) stored as one compressed list per chunk.
#pragma once

#include <cstdint>
#include <vector>

#include "raster/detail/setup.h"

namespace tessera::raster::detail {

/// Square tiles of tile_px pixels from the screen origin; the last row and
/// column are clipped by the viewport.
struct TileGrid {
  int tile_px = 64;
  int tiles_x = 0;
  int tiles_y = 0;
  int width = 0;
  int height = 0;

  int num_tiles() const { return tiles_x * tiles_y; }
};

TileGrid MakeTileGrid(int width, int height, int tile_px);

/// The tiles [tx0, tx1] × [ty0, ty1] a triangle's pixel box touches; empty
/// (no rows, no columns) when the box was clamped away.
struct TileSpan {
  std::int32_t tx0 = 0, tx1 = -1, ty0 = 0, ty1 = -1;
};

/// The bins of one chunk, CSR style: tile t's bin is
/// refs[begin[t] .. begin[t + 1]), indices into the chunk's triangles in
/// increasing (submission) order. Vectors keep their capacity across frames'
/// passes, so steady state allocates nothing.
struct ChunkBins {
  std::vector<std::uint32_t> begin;
  std::vector<std::uint32_t> refs;
  /// Scratch: each triangle's tile rectangle, found by the count pass and
  /// replayed by the fill pass, so that the fill pass reads 16 bytes per
  /// triangle instead of a RasterTriangle (~280 bytes).
  std::vector<TileSpan> rects;
};

/// Fills `bins` for `triangles` (a count pass, a prefix sum, a fill pass).
void BinTriangles(const TileGrid& grid, const std::vector<RasterTriangle>& triangles,
                  ChunkBins& bins);

}  // namespace tessera::raster::detail
