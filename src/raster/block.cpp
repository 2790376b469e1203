// The coverage descent of the tiled engine: a block of samples against a
// triangle's three edges at the block's corners (llvmpipe / Larrabee style
// trivial reject and trivial accept), exactly, in int64.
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

}  // namespace tessera::raster::detail
