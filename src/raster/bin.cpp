// Binning (detail/bin.h): a counting sort of triangle references by tile
// (small triangles) and by tile row (large ones). Each chunk bins only its
// own triangles, so chunks bin in parallel and a tile replays chunk after
// chunk in submission order.
#include <algorithm>

#include "raster/detail/bin.h"

namespace tessera::raster::detail {

TileGrid MakeTileGrid(int width, int height, int tile_px) {
  TileGrid grid;
  grid.tile_px = tile_px;
  grid.tile_shift = -1;
  for (int shift = 0; shift < 31; ++shift) {
    if (tile_px == 1 << shift) grid.tile_shift = shift;
  }
  grid.tiles_x = (width + tile_px - 1) / tile_px;
  grid.tiles_y = (height + tile_px - 1) / tile_px;
  grid.width = width;
  grid.height = height;
  return grid;
}

namespace {

// Any record type or PixelBox: all keep the pixel box in the same fields.
template <class Record>
TileSpan TilesOf(const TileGrid& grid, const Record& t) {
  const int px_min = t.px_min, px_max = t.px_max, py_min = t.py_min, py_max = t.py_max;
  if (px_min > px_max || py_min > py_max) return TileSpan{};  // box clamped away
  return TileSpan{grid.TileOf(px_min), grid.TileOf(px_max), grid.TileOf(py_min),
                  grid.TileOf(py_max)};
}

bool IsLarge(const TileGrid& grid, const TileSpan& r) {
  const int columns = r.tx1 - r.tx0 + 1;
  // int64: the product of two tile counts may exceed int32.
  return static_cast<std::int64_t>(columns) * (r.ty1 - r.ty0 + 1) > kLargeTiles &&
         columns * kLargeRowShare >= grid.tiles_x;
}

// Turns counts at [1, n] into CSR begins: begin[k] = sum of counts below k.
void PrefixSum(std::vector<std::uint32_t>& begin) {
  for (std::size_t k = 1; k < begin.size(); ++k) begin[k] += begin[k - 1];
}

// After the fill pass advanced each begin[k] to the end of range k, shifts
// the ends back into begins; keeps one array instead of two.
void RestoreBegins(std::vector<std::uint32_t>& begin) {
  for (std::size_t k = begin.size() - 1; k > 0; --k) begin[k] = begin[k - 1];
  begin[0] = 0;
}

// Bins records [0, n) whose boxes box_of(i) gives.
template <class BoxOf>
void BinRecords(const TileGrid& grid, std::size_t n, BoxOf&& box_of, ChunkBins& bins) {
  const int num_tiles = grid.num_tiles();
  bins.tiles_x = grid.tiles_x;
  bins.begin.assign(static_cast<std::size_t>(num_tiles) + 1, 0);
  bins.row_begin.assign(static_cast<std::size_t>(grid.tiles_y) + 1, 0);
  bins.rects.resize(n);
  bins.num_large = 0;
  std::uint32_t* count = bins.begin.data() + 1;
  std::uint32_t* row_count = bins.row_begin.data() + 1;
  for (std::size_t i = 0; i < n; ++i) {
    const TileSpan r = TilesOf(grid, box_of(i));
    bins.rects[i] = r;
    if (IsLarge(grid, r)) {
      ++bins.num_large;
      for (int ty = r.ty0; ty <= r.ty1; ++ty) ++row_count[ty];
      continue;
    }
    for (int ty = r.ty0; ty <= r.ty1; ++ty) {
      for (int tx = r.tx0; tx <= r.tx1; ++tx) ++count[ty * grid.tiles_x + tx];
    }
  }
  PrefixSum(bins.begin);
  PrefixSum(bins.row_begin);
  bins.refs.resize(bins.begin[num_tiles]);
  bins.large.resize(bins.row_begin[grid.tiles_y]);
  // Fill with a running cursor per tile and per row, in index order, so
  // every list increases.
  for (std::size_t i = 0; i < n; ++i) {
    const TileSpan r = bins.rects[i];
    const auto index = static_cast<std::uint32_t>(i);
    if (IsLarge(grid, r)) {
      for (int ty = r.ty0; ty <= r.ty1; ++ty) {
        bins.large[bins.row_begin[ty]++] = LargeRef{index, r.tx0, r.tx1};
      }
      continue;
    }
    for (int ty = r.ty0; ty <= r.ty1; ++ty) {
      for (int tx = r.tx0; tx <= r.tx1; ++tx) {
        bins.refs[bins.begin[ty * grid.tiles_x + tx]++] = index;
      }
    }
  }
  RestoreBegins(bins.begin);
  RestoreBegins(bins.row_begin);
}

}  // namespace

void BinTriangles(const TileGrid& grid, const std::vector<RasterTriangle>& triangles,
                  ChunkBins& bins) {
  BinRecords(
      grid, triangles.size(), [&](std::size_t i) -> const RasterTriangle& { return triangles[i]; },
      bins);
}

void BinTriangles(const TileGrid& grid, const CompactVector& triangles, ChunkBins& bins) {
  BinRecords(
      grid, triangles.size(), [&](std::size_t i) -> const CompactTriangle& { return triangles[i]; },
      bins);
}

void BinTriangles(const TileGrid& grid, int bits, const SmallVector& small,
                  const CompactVector& wide, ChunkBins& bins) {
  BinRecords(
      grid, small.size(),
      [&](std::size_t i) {
        const SmallRecord& s = small[i];
        if (!s.wide()) return SmallRecordBox(s, bits, grid.width, grid.height);
        const CompactTriangle& c = wide[s.prim];
        return PixelBox{c.px_min, c.px_max, c.py_min, c.py_max};
      },
      bins);
}

}  // namespace tessera::raster::detail
