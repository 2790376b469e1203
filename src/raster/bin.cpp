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

// Calls fn(tile) for every tile the triangle's clamped pixel box touches.
template <typename Fn>
void ForEachTile(const TileGrid& grid, const RasterTriangle& t, Fn fn) {
  if (t.px_min > t.px_max || t.py_min > t.py_max) return;  // box clamped away
  const int tx0 = t.px_min / grid.tile_px, tx1 = t.px_max / grid.tile_px;
  const int ty0 = t.py_min / grid.tile_px, ty1 = t.py_max / grid.tile_px;
  for (int ty = ty0; ty <= ty1; ++ty) {
    for (int tx = tx0; tx <= tx1; ++tx) fn(ty * grid.tiles_x + tx);
  }
}

}  // namespace

void BinTriangles(const TileGrid& grid, const std::vector<RasterTriangle>& triangles,
                  ChunkBins& bins) {
  const int num_tiles = grid.num_tiles();
  bins.begin.assign(static_cast<std::size_t>(num_tiles) + 1, 0);
  for (const RasterTriangle& t : triangles) {
    ForEachTile(grid, t, [&](int tile) { ++bins.begin[tile + 1]; });
  }
  for (int tile = 0; tile < num_tiles; ++tile) bins.begin[tile + 1] += bins.begin[tile];
  bins.refs.resize(bins.begin[num_tiles]);
  // Fill with a running cursor per tile; begin[t] is restored afterwards by
  // shifting, which keeps one array instead of two.
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    ForEachTile(grid, triangles[i], [&](int tile) {
      bins.refs[bins.begin[tile]++] = static_cast<std::uint32_t>(i);
    });
  }
  for (int tile = num_tiles; tile > 0; --tile) bins.begin[tile] = bins.begin[tile - 1];
  bins.begin[0] = 0;
}

}  // namespace tessera::raster::detail
