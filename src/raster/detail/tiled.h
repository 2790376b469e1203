// The tile stage of the tiled engine: one tile's bins replayed in submission
// order against the tile's samples, with a descent per 8x8 block (trivial
// reject / trivial accept from the edge functions at the block's corners),
// a small-triangle path vectorized over a box's samples, and the reference's
// per-sample arithmetic in SIMD lanes (simd.cpp).
#pragma once

#include <cstdint>
#include <vector>

#include "core/core.h"
#include "raster/detail/bin.h"
#include "raster/detail/setup.h"
#include "raster/detail/tile.h"

namespace tessera::raster::detail {

/// Pixels per side of a block of the coverage descent.
inline constexpr int kBlockPx = 8;

/// One chunk of a pass as the tile stage reads it: the chunk's set-up
/// triangles and its bins (tile t replays triangles[i] for the indices i of
/// TileBinReader(*bins, t), in order). The same views serve every tile of
/// the pass, so a tile builds no triangle list of its own.
/// With compact records (SetupContext::compact) the indices refer to
/// `small` (small records and stubs of the wide records in `compact`), or,
/// without `small`, to `compact`; `triangles` holds the full records that
/// compact ones point to.
struct ChunkView {
  const RasterTriangle* triangles = nullptr;
  const CompactTriangle* compact = nullptr;
  const SmallRecord* small = nullptr;
  const ChunkBins* bins = nullptr;
  std::uint32_t mesh_id = 0;
};

struct TileTables;

/// One tile's work: its pixel rectangle (inclusive, inside the viewport) and
/// the chunks whose bins of tile `tile` it replays, in chunk order.
struct TileInput {
  const SampleContext* context = nullptr;
  const TileTables* tables = nullptr;  ///< MakeTileTables(*context)
  VisibilityBuffer* visibility = nullptr;
  /// The hierarchical depth tests (with the depth test, unless turned off):
  /// a block of the descent, or a narrow box, whose stored depths are all
  /// at least as close as the triangle's nearest there is skipped, and the
  /// int32 rows skip the depth of vectors behind it (RasterizeRows32).
  bool early_depth = false;
  int tile = 0;
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  int viewport_height = 0;  ///< the frame's (small records' boxes are clamped to it)
  const ChunkView* chunks = nullptr;
  std::size_t num_chunks = 0;
};

/// What a tile did: samples written and blocks by outcome of the descent.
struct TileCounts {
  std::int64_t written = 0;
  std::int64_t blocks_rejected = 0;  ///< outside an edge: no sample tested
  std::int64_t blocks_full = 0;      ///< inside all edges: no edge test per sample
  std::int64_t blocks_partial = 0;   ///< edges tested per sample
  std::int64_t direct = 0;           ///< small triangle-tile pairs tested sample by sample
  std::int64_t narrow = 0;  ///< pairs at most a block wide, scanned row by row (no descent)
  std::int64_t narrow_rejected_hiz = 0;  ///< narrow pairs behind every block they touch
  std::int64_t rows32 = 0;  ///< pairs scanned row by row by the int32 kernel
  std::int64_t direct32 = 0;  ///< direct pairs (small boxes) tested in int32 lanes
  std::int64_t blocks_rejected_hiz = 0;  ///< inside the box but behind the block's depth
  /// int32 row vectors whose covered samples all hold depths not farther
  /// than the triangle's nearest (no depth computed)
  std::int64_t rows32_behind = 0;

  TileCounts& operator+=(const TileCounts& o) {
    written += o.written;
    blocks_rejected += o.blocks_rejected;
    blocks_full += o.blocks_full;
    blocks_partial += o.blocks_partial;
    direct += o.direct;
    blocks_rejected_hiz += o.blocks_rejected_hiz;
    rows32_behind += o.rows32_behind;
    narrow += o.narrow;
    narrow_rejected_hiz += o.narrow_rejected_hiz;
    rows32 += o.rows32;
    direct32 += o.direct32;
    return *this;
  }
};

/// Triangles whose box within a tile holds at most this many samples skip
/// the block descent: their box's samples go straight into SIMD lanes (the
/// small-triangle path), as RasterizeTriangleRect would test them one by
/// one: for a box of a few pixels the per-block and per-row set-up of the
/// descent costs more than the samples themselves.
inline constexpr int kDirectSamples = 16;

/// Widest box (pixels) the int32 row kernel scans (rows32-inl.h).
inline constexpr int kRows32Px = 16;
/// Entries its int32 lane tables are padded by: the widest target's int32
/// vector (AVX-512, 16 lanes).
inline constexpr int kTableLanes32 = 16;

/// Lanes every per-lane table is padded by: the widest target's int64
/// vector (AVX-512, 8 lanes), so a full-vector load at any table entry
/// stays inside the table.
inline constexpr int kTableLanes = 8;
/// Table entries per box width of the small-triangle path: kDirectSamples
/// rounded up to whole vectors of kTableLanes.
inline constexpr int kSmallLanes = (kDirectSamples + kTableLanes - 1) / kTableLanes * kTableLanes;

/// A small box's samples as the small-triangle paths walk them: n samples,
/// the lane tables' entries from `first` (by box width), visibility-buffer
/// indices from `base` (the box's first sample).
struct SmallBox {
  std::size_t n = 0, first = 0, base = 0;
};

inline SmallBox MakeSmallBox(const PixelRect& box, int width, int num_samples) {
  const int w = box.x1 - box.x0 + 1;
  const auto samples = static_cast<std::size_t>(num_samples);
  return SmallBox{static_cast<std::size_t>(w) * (box.y1 - box.y0 + 1) * samples,
                  static_cast<std::size_t>(w - 1) * kSmallLanes,
                  (static_cast<std::size_t>(box.y0) * width + box.x0) * samples};
}

/// The extreme sample offsets of the pattern (fixed point).
struct SampleBounds {
  std::int64_t ox_min = 0, ox_max = 0, oy_min = 0, oy_max = 0;
};

SampleBounds MakeSampleBounds(const SampleContext& context);

/// Per-frame lane tables of the tile kernel (built once per frame, read by
/// every tile). SoA doubles so that a lane reads them with one vector load.
///  - Block row: sample k of a row of kBlockPx pixels (pixel k / S, pattern
///    sample k % S) lies at row_x[k], row_y[k] pixels from the row's first
///    pixel origin (exact multiples of 2^-bits below kBlockPx).
///  - Small path, box width w (1..kDirectSamples), lane k (pixel k / S in
///    row-major order over the box, sample k % S): small_fx, small_fy at
///    [(w - 1) · kSmallLanes + k] hold its fixed-point offset from the box's
///    origin (integers below 16 · 2^16 = 2^20, exact as doubles) and
///    small_index the offset of its visibility-buffer index from the index
///    of the box's first sample.
struct TileTables {
  DepthFormat format = DepthFormat::kF32Reversed;
  int depth_bits = 0;         ///< 24 or 16 for the integer formats, else 0
  double depth_levels = 0.0;  ///< 2^depth_bits - 1
  double unit = 1.0;          ///< 2^-bits: one fixed-point unit in pixels
  int num_samples = 0;
  int row_samples = 0;  ///< kBlockPx · S
  SampleBounds bounds;
  std::vector<double> row_x, row_y;
  std::vector<double> small_fx, small_fy;
  std::vector<std::int64_t> small_index;
  /// Int32 row kernel: sample k of a row of kRows32Px pixels (pixel k / S,
  /// pattern sample k % S) is lane_ox[k], lane_oy[k] fixed-point units from
  /// the row's first pixel origin (below 17 · 2^16, exact in int32).
  std::vector<std::int32_t> lane_ox, lane_oy;
  /// small_fx, small_fy and small_index in int32, for the int32 small path.
  std::vector<std::int32_t> small_fx32, small_fy32, small_index32;
};

TileTables MakeTileTables(const SampleContext& context);

/// Per-triangle constants of the block descent (exact, int64).
struct BlockClass {
  bool reject = false;  ///< some edge is negative (with bias) at every sample
  bool full = false;    ///< every edge is non-negative (with bias) at every sample
};

/// Classifies the samples of pixels [bx0, bx1] x [by0, by1] against the
/// triangle. The edge functions are affine, so their extremes over the box
/// of sample positions lie at its corners; every corner is inside the
/// viewport, hence in the fixed-point range, so the values are exact.
BlockClass ClassifyBlock(const RasterTriangle& t, int bits, const SampleBounds& bounds,
                         const PixelRect& block);

/// A stored depth at least as close as the one any sample of `block` would
/// get from the triangle's depth plane (before the depth test), so that a
/// block whose farthest stored depth is not farther than it can be skipped.
/// The plane is affine, so its extremes over the block's sample box lie at
/// the box corners; a margin covers the rounding of the per-sample
/// evaluation (see block.cpp), and clamping and storing are monotonic. For
/// the exact contract's depth (the fast one has FastNearestDepth).
float NearestBlockDepth(const RasterTriangle& t, int bits, const SampleBounds& bounds,
                        const PixelRect& block, DepthFormat format);

/// A stored depth at least as close as any the fast contract gives a
/// covered sample of a triangle with fp32 terms z0, dz1, dz2 (finite), from
/// the terms alone: the fast value rounds a convex combination of z0,
/// z0 + dz1 and z0 + dz2, and the margin holds that rounding (block.cpp,
/// docs/verification.md "Uses of the bound"). One value for every block
/// the triangle touches; no depth plane needed.
float FastNearestDepth(float z0, float dz1, float dz2, DepthFormat format);
inline float FastNearestDepth(const FastDepth& f, DepthFormat format) {
  return FastNearestDepth(f.z0, f.dz1, f.dz2, format);
}

/// The same for pixels [bx0, bx1] x [by0, by1] of a frame's sample context
/// (computes the pattern's bounds on every call).
BlockClass ClassifyBlock(const RasterTriangle& t, const SampleContext& context, int bx0, int bx1,
                         int by0, int by1);

}  // namespace tessera::raster::detail
