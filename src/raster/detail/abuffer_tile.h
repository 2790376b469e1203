// The A-buffer's tile stage: one tile's bin (in submission order) resolved
// into per-pixel fragment lists in a tile-resident pool; abuffer.cpp sets up
// and bins the frame, abuffer_tile.cpp consumes one tile.
#pragma once

#include <cstdint>
#include <vector>

#include "core/core.h"
#include "raster/detail/abuffer.h"
#include "raster/detail/tile.h"

namespace tessera::raster::detail {

/// A bin entry of the A-buffer: the triangle, its instance and its opacity.
struct ABufferTriangle {
  const RasterTriangle* triangle = nullptr;
  std::uint32_t mesh_id = 0;
  float alpha = 1.0f;  ///< material opacity; below 1 the triangle is transparent
};

/// Frame constants of the tile stage.
struct ABufferContext {
  const SampleContext* sample = nullptr;
  MaskKernel kernel;
  DepthKernel depth;                      ///< used for the f32 depth formats
  const SampleOffsets* offsets = nullptr;  ///< the pattern in pixels, for `depth`
  int budget = 8;  ///< fragments per pixel
  std::uint64_t full_mask = 0;
  VisibilityBuffer* opaque = nullptr;  ///< optional per-sample opaque visibility
};

/// Asks the kernel to back the whole 2 MiB pages inside [data, data + bytes)
/// with transparent huge pages before they are first touched (advice only:
/// no result depends on it). A frame's fresh arrays otherwise cost one page
/// fault per 4 KiB, measured at as much time as the setup itself.
void AdviseHugePages(const void* data, std::size_t bytes);

/// The fragments of the tiles one thread ran, kept until the frame's lists
/// are gathered: chunks of reserved memory (advised for huge pages) that are
/// appended to and never moved, so tile results point into them.
class FragmentArena {
 public:
  /// Room for n more fragments in one chunk; returns where they will go.
  Fragment* Reserve(std::size_t n);
  /// Appends n fragments (within the last Reserve).
  void Append(const Fragment* data, std::size_t n) {
    chunks_.back().insert(chunks_.back().end(), data, data + n);
  }

 private:
  std::vector<std::vector<Fragment>> chunks_;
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
  std::vector<Fragment> pool;
  std::vector<PixelList> lists;
  std::vector<std::uint64_t> masks;
  MaskTable table;
  FragmentArena arena;  ///< the thread's tile results
};

/// One tile's fragment lists, pixels in row-major order within the tile.
struct ABufferTileResult {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  std::vector<std::uint32_t> counts;    ///< fragments per pixel
  const Fragment* fragments = nullptr;  ///< the pixels' lists, concatenated (in an arena)
  std::vector<std::uint8_t> approximated;
  ListCounts list_counts;
  std::size_t pool_bytes = 0;  ///< the tile's working set (pool and sample buffers)
};

/// Runs the tile [x0, x1] × [y0, y1] over `triangles` (submission order).
void RasterizeABufferTile(const ABufferContext& context,
                          const std::vector<ABufferTriangle>& triangles, ABufferScratch& scratch,
                          ABufferTileResult& result);

}  // namespace tessera::raster::detail
