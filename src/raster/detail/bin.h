// Binning: the tile grid of a frame and, per chunk of submitted triangles,
// each tile's bin (the chunk's triangles whose bounding box touches the tile,
// in submission order). Small triangles are stored as one reference per tile
// they touch; large ones once per tile row they span, with their column
// range, so a full-screen triangle costs a few dozen entries instead of one
// per tile. A tile's replay order merges the two (TileBinReader).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "raster/detail/setup.h"

namespace tessera::raster::detail {

/// Square tiles of tile_px pixels from the screen origin; the last row and
/// column are clipped by the viewport.
struct TileGrid {
  int tile_px = 64;
  int tile_shift = 6;  ///< log2(tile_px) when that is a power of two, else -1
  int tiles_x = 0;
  int tiles_y = 0;
  int width = 0;
  int height = 0;

  int num_tiles() const { return tiles_x * tiles_y; }
  /// The tile row or column of a pixel coordinate (>= 0): a shift for the
  /// usual power-of-two sizes, which binning does four times per triangle.
  int TileOf(int px) const { return tile_shift >= 0 ? px >> tile_shift : px / tile_px; }
};

TileGrid MakeTileGrid(int width, int height, int tile_px);

/// The tiles [tx0, tx1] × [ty0, ty1] a triangle's pixel box touches; empty
/// (no rows, no columns) when the box was clamped away.
struct TileSpan {
  std::int32_t tx0 = 0, tx1 = -1, ty0 = 0, ty1 = -1;
};

/// A triangle is binned by tile rows (ChunkBins::large) instead of per tile
/// when its span covers more than kLargeTiles tiles and at least
/// 1/kLargeRowShare of a row's tiles: every tile of a row tests every entry
/// of the row, so narrower triangles cost the tile stage more than their
/// per-tile references cost the binning (measured: soups of 45 px
/// triangles at 8 px tiles, 240 tiles a row, made the tile stage 30% slower
/// with rows for all spans above 16 tiles; docs/performance.md).
inline constexpr int kLargeTiles = 16;
inline constexpr int kLargeRowShare = 4;

/// A large triangle in the list of one tile row: the tiles [tx0, tx1] of
/// that row hold it.
struct LargeRef {
  std::uint32_t index = 0;  ///< into the chunk's triangles
  std::int32_t tx0 = 0, tx1 = -1;
};

/// The bins of one chunk, CSR style, both lists in increasing (submission)
/// order of indices into the chunk's triangles:
///  - small triangles: tile t's references refs[begin[t] .. begin[t + 1]);
///  - large triangles (see kLargeTiles): tile row r's entries
///    large[row_begin[r] .. row_begin[r + 1]), each with its columns.
/// A triangle is in exactly one of the two. Vectors keep their capacity
/// across frames' passes, so steady state allocates nothing.
struct ChunkBins {
  int tiles_x = 0;
  std::vector<std::uint32_t> begin;
  std::vector<std::uint32_t> refs;
  std::vector<std::uint32_t> row_begin;
  std::vector<LargeRef> large;
  std::uint32_t num_large = 0;  ///< large triangles (each has one entry per row it spans)
  /// Scratch: each triangle's tile rectangle, found by the count pass and
  /// replayed by the fill pass, so that the fill pass reads 16 bytes per
  /// triangle instead of its record (the tiled engine lends each chunk its
  /// worker's).
  std::vector<TileSpan> rects;

  /// Bytes the bins hold (capacity, not use), for the workspaces' bytes().
  std::size_t bytes() const {
    return (begin.capacity() + refs.capacity() + row_begin.capacity()) * sizeof(std::uint32_t) +
           large.capacity() * sizeof(LargeRef) + rects.capacity() * sizeof(TileSpan);
  }
};

/// Fills `bins` for `triangles` (a count pass, a prefix sum, a fill pass).
void BinTriangles(const TileGrid& grid, const std::vector<RasterTriangle>& triangles,
                  ChunkBins& bins);
/// The same for compact records (indices into them).
void BinTriangles(const TileGrid& grid, const CompactVector& triangles, ChunkBins& bins);
/// The same for a batch's small records and stubs (indices into `small`),
/// with `bits` sub-pixel bits.
void BinTriangles(const TileGrid& grid, int bits, const SmallVector& small,
                  const CompactVector& wide, ChunkBins& bins);

/// One tile's bin of one chunk in replay order: the two-way merge of the
/// tile's references and the large entries of its row whose columns contain
/// it. Both lists increase and a triangle is in only one, so the merge is
/// exactly the submission order that one reference per touched tile would
/// give. Reads in pieces into the caller's buffer, so no per-tile list is
/// ever built.
class TileBinReader {
 public:
  TileBinReader(const ChunkBins& bins, int tile)
      : ref_(bins.refs.data() + bins.begin[tile]),
        ref_end_(bins.refs.data() + bins.begin[tile + 1]) {
    // Most chunks hold no large triangle: then no division for the row (a
    // reader is made twice per tile and chunk: 16 M times for sphere_1m at
    // 8 px tiles).
    if (bins.num_large == 0) return;
    const int ty = tile / bins.tiles_x;
    large_ = bins.large.data() + bins.row_begin[ty];
    large_end_ = bins.large.data() + bins.row_begin[ty + 1];
    tx_ = tile - ty * bins.tiles_x;
    SkipLarge();
  }

  /// Whether no large triangle holds the tile (then its references alone
  /// are the bin, in place: refs() and num_refs()).
  bool refs_only() const { return large_ == large_end_; }
  const std::uint32_t* refs() const { return ref_; }
  std::size_t num_refs() const { return static_cast<std::size_t>(ref_end_ - ref_); }

  /// Nothing (left) to replay.
  bool done() const { return ref_ == ref_end_ && large_ == large_end_; }

  /// Writes the next at most `capacity` indices to `out`; returns how many
  /// (0 once done).
  std::size_t Read(std::uint32_t* out, std::size_t capacity) {
    std::size_t n = 0;
    while (n < capacity && large_ != large_end_) {
      const std::uint32_t next_large = large_->index;
      while (n < capacity && ref_ != ref_end_ && *ref_ < next_large) out[n++] = *ref_++;
      if (n == capacity) return n;
      out[n++] = next_large;
      ++large_;
      SkipLarge();
    }
    while (n < capacity && ref_ != ref_end_) out[n++] = *ref_++;
    return n;
  }

  /// Calls fn(index) for every index left, in order.
  template <class Fn>
  void ForEach(Fn&& fn) {
    std::uint32_t piece[256];
    while (const std::size_t n = Read(piece, 256)) {
      for (std::size_t k = 0; k < n; ++k) fn(piece[k]);
    }
  }

 private:
  // Advances to the row's next entry whose columns contain the tile.
  void SkipLarge() {
    while (large_ != large_end_ && (tx_ < large_->tx0 || tx_ > large_->tx1)) ++large_;
  }

  const std::uint32_t* ref_;
  const std::uint32_t* ref_end_;
  const LargeRef* large_ = nullptr;
  const LargeRef* large_end_ = nullptr;
  std::int32_t tx_ = 0;
};

}  // namespace tessera::raster::detail
