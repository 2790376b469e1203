// The A-buffer's tile stage, plainly (detail/abuffer_tile.h
// RasterizeABufferTileSimple): the oracle of the fast path. Three phases over
// the tile's bin, so that the result does not depend on submission order:
//  1. opaque triangles: per-sample depth test (strict, so ties keep the
//     earlier triangle, i.e. the lower mesh and primitive id), as the z-buffer;
//  2. transparent triangles: per pixel a fragment of the samples it covers in
//     front of the opaque surface there (per-sample depth resolution),
//     inserted into the pixel's list (merging one surface's pieces);
//  3. each pixel's opaque samples grouped by surface into opaque fragments,
//     inserted last; the lists are copied out.
// Coverage comes from the SIMD mask kernel per pixel row, after the tiled
// engine's 8x8 block descent (trivial reject / trivial accept).
#include <cstdint>
#include <vector>

#include "raster/detail/abuffer_run.h"
#include "raster/detail/abuffer_tile.h"

namespace tessera::raster::detail {

namespace {

// The plain run: phases 1 and 3 as ABufferRun has them, over the whole tile,
// and every transparent fragment inserted in order.
class TileRun : public ABufferRun {
 public:
  TileRun(const ABufferContext& context, const std::vector<ABufferTriangle>& triangles,
          ABufferScratch& scratch, const TileRect& tile)
      : ABufferRun(context, triangles, scratch, tile) {}

  void Transparent(std::uint32_t i, ListCounts& counts) {
    const ABufferTriangle& tri = tris_[i];
    ForEachCoveredPixel(c_, area_, *tri.triangle, s_, [&](int px, int py, std::uint64_t mask) {
      if (float_depth_) c_.depth.depths(PixelOf(i, px, py, mask), s_.lane_depths.data());
      const Fragment f = FrontFragment(tri, px, py, mask);
      if (f.coverage == 0) return;
      InsertFragment(sc_.format, c_.budget, c_.full_mask, f, List(px, py), counts);
    });
  }
};

}  // namespace

void RasterizeABufferTileSimple(const ABufferContext& context,
                                const std::vector<ABufferTriangle>& triangles,
                                ABufferScratch& scratch, ABufferTileResult& result) {
  const TileRect tile{result.x0, result.y0, result.x1, result.y1};
  PrepareScratch(context, static_cast<std::size_t>(tile.width()) * tile.height(), scratch);
  TileRun run(context, triangles, scratch, tile);
  RunPhases(run, triangles, tile, result.list_counts);
  CopyOutLists(context, tile, scratch, result);
}

}  // namespace tessera::raster::detail
