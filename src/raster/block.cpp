// The tiled engine's portable tile kernel: per triangle of the tile's bins, a
// descent over the 8x8 blocks of its box (llvmpipe / Larrabee style trivial
// reject and accept at block corners), then the reference's per-sample
// coverage, depth and barycentric arithmetic on the surviving blocks.
#include <algorithm>

#include "raster/detail/fixed.h"
#include "raster/detail/tiled.h"

namespace tessera::raster::detail {

BlockClass ClassifyBlock(const RasterTriangle& t, const SampleContext& context, int bx0, int bx1,
                         int by0, int by1) {
  const int bits = context.subpixel_bits;
  const std::vector<std::int64_t>& ox = *context.sample_x;
  const std::vector<std::int64_t>& oy = *context.sample_y;
  const auto [ox_min, ox_max] = std::minmax_element(ox.begin(), ox.end());
  const auto [oy_min, oy_max] = std::minmax_element(oy.begin(), oy.end());
  const std::int64_t sx_lo = SampleToFixed(bx0, *ox_min, bits);
  const std::int64_t sx_hi = SampleToFixed(bx1, *ox_max, bits);
  const std::int64_t sy_lo = SampleToFixed(by0, *oy_min, bits);
  const std::int64_t sy_hi = SampleToFixed(by1, *oy_max, bits);
  BlockClass c;
  c.full = true;
  for (const Edge& e : t.edges) {
    // E = dx·(py - y0) - dy·(px - x0): increasing in px iff dy < 0, in py iff dx > 0.
    const std::int64_t hi = EvaluateEdge(e, e.dy < 0 ? sx_hi : sx_lo, e.dx > 0 ? sy_hi : sy_lo);
    const std::int64_t lo = EvaluateEdge(e, e.dy < 0 ? sx_lo : sx_hi, e.dx > 0 ? sy_lo : sy_hi);
    if (hi + e.bias < 0) {
      c.reject = true;
      c.full = false;
      return c;
    }
    if (lo + e.bias < 0) c.full = false;
  }
  return c;
}

namespace {

// The samples of pixels [bx0, bx1] x [by0, by1] of one triangle, in the
// reference's arithmetic; `full` skips the edge tests (all pass).
std::int64_t RasterizeBlock(const RasterTriangle& t, std::uint32_t mesh_id,
                            const TileInput& input, int bx0, int bx1, int by0, int by1,
                            bool full) {
  const SampleContext& context = *input.context;
  const int bits = context.subpixel_bits;
  const std::vector<std::int64_t>& ox = *context.sample_x;
  const std::vector<std::int64_t>& oy = *context.sample_y;
  const int num_samples = static_cast<int>(ox.size());
  VisibilityBuffer& vis = *input.visibility;
  std::int64_t written = 0;
  for (int py = by0; py <= by1; ++py) {
    for (int px = bx0; px <= bx1; ++px) {
      for (int s = 0; s < num_samples; ++s) {
        const std::int64_t sx = SampleToFixed(px, ox[s], bits);
        const std::int64_t sy = SampleToFixed(py, oy[s], bits);
        const std::int64_t e0 = EvaluateEdge(t.edges[0], sx, sy);
        const std::int64_t e1 = EvaluateEdge(t.edges[1], sx, sy);
        const std::int64_t e2 = EvaluateEdge(t.edges[2], sx, sy);
        if (!full && (e0 + t.edges[0].bias < 0 || e1 + t.edges[1].bias < 0 ||
                      e2 + t.edges[2].bias < 0)) {
          continue;
        }
        const std::size_t index =
            (static_cast<std::size_t>(py) * context.width + px) * num_samples + s;
        const float depth = SampleDepth(t, sx, sy, bits, context.format);
        if (!DepthCloser(context.format, depth, vis.depth[index])) continue;
        const glm::dvec3 beta = PerspectiveBary(t, e0, e1, e2);
        vis.depth[index] = depth;
        vis.mesh_id[index] = mesh_id;
        vis.prim_id[index] = t.prim;
        vis.b1[index] = static_cast<float>(beta.y);
        vis.b2[index] = static_cast<float>(beta.z);
        ++written;
      }
    }
  }
  return written;
}

}  // namespace

void RasterizeTileScalar(const TileInput& input, TileCounts& counts) {
  for (std::size_t i = 0; i < input.num_triangles; ++i) {
    const RasterTriangle& t = *input.triangles[i].triangle;
    const int x0 = std::max(t.px_min, input.x0), x1 = std::min(t.px_max, input.x1);
    const int y0 = std::max(t.py_min, input.y0), y1 = std::min(t.py_max, input.y1);
    // Blocks are aligned to the tile's origin (tile_px is a multiple of 8).
    for (int by = input.y0 + (y0 - input.y0) / kBlockPx * kBlockPx; by <= y1; by += kBlockPx) {
      for (int bx = input.x0 + (x0 - input.x0) / kBlockPx * kBlockPx; bx <= x1;
           bx += kBlockPx) {
        const int bx0 = std::max(bx, x0), bx1 = std::min(bx + kBlockPx - 1, x1);
        const int by0 = std::max(by, y0), by1 = std::min(by + kBlockPx - 1, y1);
        const BlockClass c = ClassifyBlock(t, *input.context, bx0, bx1, by0, by1);
        if (c.reject) {
          ++counts.blocks_rejected;
          continue;
        }
        ++(c.full ? counts.blocks_full : counts.blocks_partial);
        counts.written += RasterizeBlock(t, input.triangles[i].mesh_id, input, bx0, bx1, by0,
                                         by1, c.full);
      }
    }
  }
}

}  // namespace tessera::raster::detail
