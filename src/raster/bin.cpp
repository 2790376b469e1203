// Binning (detail/bin.h): a counting sort of triangle references by tile.
// Each chunk bins only its own triangles, so chunks bin in parallel and a
// tile replays chunk after chunk in submission order.
#include <algorithm>

#include "raster/detail/bin.h"

namespace tessera::raster::detail {

TileGrid MakeTileGrid(int width, int height, int tile_px) {
  TileGrid grid;
  grid.tile_px = tile_px;
  grid.tiles_x = (width + tile_px - 1) / tile_px;
  grid.tiles_y = (height + tile_px - 1) / tile_px;
  grid.width = width;
  grid.height = height;
  return grid;
}

namespace {

TileSpan TilesOf(const TileGrid& grid, const RasterTriangle& t) {
  if (t.px_min > t.px_max || t.py_min > t.py_max) return TileSpan{};  // box clamped away
  return TileSpan{t.px_min / grid.tile_px, t.px_max / grid.tile_px, t.py_min / grid.tile_px,
                  t.py_max / grid.tile_px};
}

}  // namespace

void BinTriangles(const TileGrid& grid, const std::vector<RasterTriangle>& triangles,
                  ChunkBins& bins) {
  const int num_tiles = grid.num_tiles();
  bins.begin.assign(static_cast<std::size_t>(num_tiles) + 1, 0);
  bins.rects.resize(triangles.size());
  std::uint32_t* count = bins.begin.data() + 1;
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    const TileSpan r = TilesOf(grid, triangles[i]);
    bins.rects[i] = r;
    for (int ty = r.ty0; ty <= r.ty1; ++ty) {
      for (int tx = r.tx0; tx <= r.tx1; ++tx) ++count[ty * grid.tiles_x + tx];
    }
  }
  for (int tile = 0; tile < num_tiles; ++tile) bins.begin[tile + 1] += bins.begin[tile];
  bins.refs.resize(bins.begin[num_tiles]);
  // Fill with a running cursor per tile; begin[t] is restored afterwards by
  // shifting, which keeps one array instead of two.
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    const TileSpan r = bins.rects[i];
    for (int ty = r.ty0; ty <= r.ty1; ++ty) {
      for (int tx = r.tx0; tx <= r.tx1; ++tx) {
        bins.refs[bins.begin[ty * grid.tiles_x + tx]++] = static_cast<std::uint32_t>(i);
      }
    }
  }
  for (int tile = num_tiles; tile > 0; --tile) bins.begin[tile] = bins.begin[tile - 1];
  bins.begin[0] = 0;
}

}  // namespace tessera::raster::detail
