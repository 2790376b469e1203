// The A-buffer's tile stage: one tile's bin (in submission order) resolved
// into per-pixel fragment lists in a tile-resident pool; abuffer.cpp sets up
// and bins the frame, abuffer_tile.cpp consumes one tile (the fast path),
// abuffer_tile_simple.cpp does the same plainly (its oracle); the run logic
// the two share is detail/abuffer_run.h.
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/core.h"
#include "raster/detail/abuffer.h"
#include "raster/detail/fixed.h"
#include "raster/detail/tile.h"
#include "raster/detail/tiled.h"
#include "raster/raster.h"

namespace tessera::raster::detail {

/// A bin entry of the A-buffer: the triangle, its instance and its opacity.
struct ABufferTriangle {
  const RasterTriangle* triangle = nullptr;
  std::uint32_t mesh_id = 0;
  float alpha = 1.0f;  ///< material opacity; below 1 the triangle is transparent
};

/// The fast path's sub-tile: 32 × 32 pixels' lists (about 6 fragments of
/// 40 B each on glass) and 16 samples' depth and owner (128 KiB) stay in a
/// 1 MiB L2 cache, where a 64 px tile's four times as many did not (glass
/// at 16 samples, 1 thread: tile stage 1.71 s of CPU at --tile 32 against
/// 2.47 s at 64, the lists' cache misses the difference; 16 px: 2.23 s, the
/// per-triangle work repeated).
inline constexpr int kABufferSubTilePx = 32;

/// Which tile stage runs: kFast (RasterizeABufferTile) or kSimple
/// (RasterizeABufferTileSimple), which gives the identical lists.
enum class ABufferTilePath { kFast, kSimple };

/// Frame constants of the tile stage.
struct ABufferContext {
  const SampleContext* sample = nullptr;
  MaskKernel kernel;
  DepthKernel depth;                      ///< used for the f32 depth formats
  ABufferTilePath path = ABufferTilePath::kFast;
  const SampleOffsets* offsets = nullptr;  ///< the pattern in pixels, for `depth`
  int budget = 8;  ///< fragments per pixel
  std::uint64_t full_mask = 0;
  VisibilityBuffer* opaque = nullptr;  ///< optional per-sample opaque visibility
  /// ABufferOrder::kExact: the tiles flag their crossing pixels
  /// (detail/abuffer_order.h).
  bool exact_order = true;
};

/// The flag bytes in a tile result (kListApproximated, kListCrossing) of
/// `count` finished lists.
void ListFlags(const ABufferContext& context, const PixelList* lists, int count,
               std::uint8_t* flags);

/// Asks the kernel to back the whole 2 MiB pages inside [data, data + bytes)
/// with transparent huge pages before they are first touched (advice only:
/// no result depends on it). A frame's fresh arrays otherwise cost one page
/// fault per 4 KiB, measured at as much time as the setup itself.
void AdviseHugePages(const void* data, std::size_t bytes);

/// The fragments of the tiles one thread ran, kept until their band's lists
/// are gathered: chunks of reserved memory (advised for huge pages) that are
/// appended to and never moved, so tile results point into them; Reset
/// empties them for the next band and keeps the memory (touched once).
/// A tile writes its fragments in place: Reserve gives room for at most n
/// in one chunk, Commit keeps the first ones written there.
class FragmentArena {
 public:
  /// Room for n more fragments in one chunk; returns where they will go.
  Fragment* Reserve(std::size_t n);
  /// The first n of the last Reserve's fragments, written, are the arena's.
  void Commit(std::size_t n) { chunks_[current_].size += n; }
  void Reset() {
    for (Chunk& chunk : chunks_) chunk.size = 0;
    current_ = 0;
  }
  /// Bytes the arena holds (capacity).
  std::size_t bytes() const {
    std::size_t n = 0;
    for (const Chunk& chunk : chunks_) n += chunk.capacity * sizeof(Fragment);
    return n;
  }

 private:
  // Fragment is an implicit-lifetime type: malloc's memory holds its
  // objects, and pages not written are never touched (a vector would
  // initialize its elements).
  struct Free {
    void operator()(Fragment* p) const;
  };
  struct Chunk {
    std::unique_ptr<Fragment[], Free> data;
    std::size_t size = 0, capacity = 0;
  };
  std::vector<Chunk> chunks_;
  std::size_t current_ = 0;  // the chunk being appended to
};

/// Per-thread scratch reused by every tile the thread runs (no allocation
/// per tile once grown): the tile's per-sample opaque depth and owner, the
/// fragment pool and a row of masks.
struct ABufferScratch {
  // Per sample of the tile, plus kDepthLanePad entries so that a depth
  // kernel's last lane group of the last pixel stays inside.
  std::vector<float> depth;
  std::vector<std::uint32_t> owner;  ///< index into the tile's triangles, or kNoHit
  std::vector<float> lane_depths;    ///< one pixel's sample depths (DepthsFn)
  /// The lists' slots, budget + 1 per pixel: the whole tile's on the plain
  /// path, one sub-tile's (reused by each) on the fast path.
  std::vector<Fragment> pool;
  std::vector<PixelList> lists;
  std::vector<Fragment> replay;  ///< budget + 1 fragments for SettleList
  std::vector<std::uint64_t> masks;
  std::vector<FrontPixel> front_pixels;  ///< the fast path's kernel output (FrontBlockFn)
  /// The fast path's triangles per sub-tile (indices into the tile's bin).
  std::vector<std::vector<std::uint32_t>> sub_tile_triangles;
  MaskTable table;
  FragmentArena arena;  ///< the thread's tile results
};

/// One tile's fragment lists, pixels in row-major order within the tile.
struct ABufferTileResult {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  std::vector<std::uint32_t> counts;    ///< fragments per pixel
  /// The lists are in `fragments` (in an arena) in the order the tile
  /// finished them: row-major per sub-tile on the fast path, so each row of
  /// the tile is a few runs of contiguous lists, `run_px` pixels each (the
  /// last one of a row maybe fewer). run_starts[row · runs + k] is where run
  /// k of tile row `row` starts, with runs = ceil(width / run_px).
  int run_px = 1;
  std::vector<std::uint32_t> run_starts;
  const Fragment* fragments = nullptr;
  std::vector<std::uint8_t> approximated;  ///< per pixel: ListFlags
  ListCounts list_counts;
  /// The tile's working set (its pool slots and sample buffers): what the
  /// tile needs, not what the reused scratch holds.
  std::size_t pool_bytes = 0;
};

/// Runs the tile [x0, x1] × [y0, y1] over `triangles` (submission order):
/// per sub-tile of kABufferSubTilePx (so that its lists and sample buffers
/// stay in the core's cache), transparent fragments appended and sorted once
/// per pixel, the per-sample front test in SIMD lanes (f32 formats).
void RasterizeABufferTile(const ABufferContext& context,
                          const std::vector<ABufferTriangle>& triangles, ABufferScratch& scratch,
                          ABufferTileResult& result);

/// The same lists, plainly: one pass over the whole tile, every fragment
/// inserted in order (InsertFragment), the per-sample work in scalar loops.
/// The fast path's oracle.
void RasterizeABufferTileSimple(const ABufferContext& context,
                                const std::vector<ABufferTriangle>& triangles,
                                ABufferScratch& scratch, ABufferTileResult& result);

/// RasterizeABuffer (raster.h) with its tile stage on `path` and its frame
/// memory in `workspace`.
void RasterizeABufferOnPath(const scene::Scene& scene, const RenderOptions& options,
                            const SamplePattern& pattern, const ABufferTargets& targets,
                            ABufferTilePath path, Stats& stats, ABufferWorkspace& workspace);
/// The same with frame memory of its own.
void RasterizeABufferOnPath(const scene::Scene& scene, const RenderOptions& options,
                            const SamplePattern& pattern, const ABufferTargets& targets,
                            ABufferTilePath path, Stats& stats);

// ---------------------------------------------------------------------------
// Shared by both tile paths
// ---------------------------------------------------------------------------

/// Pixels [x0, x1] × [y0, y1]: a tile, or a part of one.
struct TileRect {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  int width() const { return x1 - x0 + 1; }
  int height() const { return y1 - y0 + 1; }
};

/// Calls fn(px, py, mask) for every pixel of `area` (its origin a multiple
/// of kBlockPx from the tile's) that the triangle covers at some sample, in
/// row-major order within each 8x8 block; `scratch` gives the mask table
/// and row.
template <typename Fn>
void ForEachCoveredPixel(const ABufferContext& context, const TileRect& area,
                         const RasterTriangle& t, ABufferScratch& scratch, Fn fn) {
  const int x0 = std::max(t.px_min, area.x0), x1 = std::min(t.px_max, area.x1);
  const int y0 = std::max(t.py_min, area.y0), y1 = std::min(t.py_max, area.y1);
  if (x0 > x1 || y0 > y1) return;
  FillMaskTable(t, *context.sample, scratch.table);
  MaskRow row{&t, &scratch.table, context.sample->subpixel_bits, 0, -1, 0};
  for (int by = area.y0 + (y0 - area.y0) / kBlockPx * kBlockPx; by <= y1; by += kBlockPx) {
    for (int bx = area.x0 + (x0 - area.x0) / kBlockPx * kBlockPx; bx <= x1; bx += kBlockPx) {
      const int bx0 = std::max(bx, x0), bx1 = std::min(bx + kBlockPx - 1, x1);
      const int by0 = std::max(by, y0), by1 = std::min(by + kBlockPx - 1, y1);
      const BlockClass c = ClassifyBlock(t, *context.sample, bx0, bx1, by0, by1);
      if (c.reject) continue;
      for (int py = by0; py <= by1; ++py) {
        if (c.full) {
          for (int px = bx0; px <= bx1; ++px) fn(px, py, context.full_mask);
          continue;
        }
        row.x0 = bx0;
        row.x1 = bx1;
        row.py = py;
        context.kernel.run(row, scratch.masks.data());
        for (int px = bx0; px <= bx1; ++px) {
          if (const std::uint64_t m = scratch.masks[px - bx0]; m != 0) fn(px, py, m);
        }
      }
    }
  }
}

/// Fixed-point position of sample s of pixel (px, py).
struct SamplePoint {
  std::int64_t x, y;
};
inline SamplePoint PointOf(const SampleContext& c, int px, int py, int s) {
  return {SampleToFixed(px, (*c.sample_x)[s], c.subpixel_bits),
          SampleToFixed(py, (*c.sample_y)[s], c.subpixel_bits)};
}

inline glm::dvec3 BaryAt(const RasterTriangle& t, const SamplePoint& p) {
  return PerspectiveBary(t, EvaluateEdge(t.edges[0], p.x, p.y), EvaluateEdge(t.edges[1], p.x, p.y),
                         EvaluateEdge(t.edges[2], p.x, p.y));
}

/// The lists of `pixels` pixels (`budget` + 1 slots each) emptied and their
/// per-sample depth and owner cleared; the row of masks sized.
void PrepareScratch(const ABufferContext& context, std::size_t pixels, ABufferScratch& scratch);

/// Copies the tile's lists (scratch.lists holds the whole tile's), pixels in
/// row-major order, into the thread's arena and fills `result` (counts,
/// one run per row, flags, pool bytes).
void CopyOutLists(const ABufferContext& context, const TileRect& tile, ABufferScratch& scratch,
                  ABufferTileResult& result);

}  // namespace tessera::raster::detail
