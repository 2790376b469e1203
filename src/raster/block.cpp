// The coverage descent of the tiled engine: a block of samples against a
// triangle's three edges at the block's corners (llvmpipe / Larrabee style
// trivial reject and trivial accept), exactly, in int64; and the block's
// hierarchical depth test (conservative bounds of a depth plane and of the
// stored depths over a block).
#include <algorithm>
#include <cmath>

#include "raster/detail/fixed.h"
#include "raster/detail/tiled.h"

namespace tessera::raster::detail {

SampleBounds MakeSampleBounds(const SampleContext& context) {
  const auto [ox_min, ox_max] =
      std::minmax_element(context.sample_x->begin(), context.sample_x->end());
  const auto [oy_min, oy_max] =
      std::minmax_element(context.sample_y->begin(), context.sample_y->end());
  return SampleBounds{*ox_min, *ox_max, *oy_min, *oy_max};
}

TileTables MakeTileTables(const SampleContext& context) {
  TileTables tab;
  const int num_samples = static_cast<int>(context.sample_x->size());
  const int bits = context.subpixel_bits;
  tab.format = context.format;
  tab.depth_bits = context.format == DepthFormat::kU24   ? 24
                   : context.format == DepthFormat::kU16 ? 16
                                                         : 0;
  tab.depth_levels = std::ldexp(1.0, tab.depth_bits) - 1.0;
  tab.unit = std::ldexp(1.0, -bits);
  tab.num_samples = num_samples;
  tab.row_samples = kBlockPx * num_samples;
  tab.bounds = MakeSampleBounds(context);
  const double unit = tab.unit;
  const std::size_t row_entries = static_cast<std::size_t>(tab.row_samples) + kTableLanes;
  tab.row_x.assign(row_entries, 0.0);
  tab.row_y.assign(row_entries, 0.0);
  for (int k = 0; k < tab.row_samples; ++k) {
    const std::int64_t ox = (*context.sample_x)[k % num_samples];
    tab.row_x[k] = (k / num_samples) + static_cast<double>(ox) * unit;
    tab.row_y[k] = static_cast<double>((*context.sample_y)[k % num_samples]) * unit;
  }
  const std::size_t lane_entries =
      static_cast<std::size_t>(kRows32Px) * num_samples + kTableLanes32;
  tab.lane_ox.assign(lane_entries, 0);
  tab.lane_oy.assign(lane_entries, 0);
  for (std::size_t k = 0; k < lane_entries; ++k) {
    const std::size_t s = k % num_samples;
    tab.lane_ox[k] = static_cast<std::int32_t>(
        SampleToFixed(static_cast<int>(k / num_samples), (*context.sample_x)[s], bits));
    tab.lane_oy[k] = static_cast<std::int32_t>((*context.sample_y)[s]);
  }
  // Entries past a box's last sample (rows below the box) are computed too
  // but masked off by the kernel; a box has at most kDirectSamples samples.
  const std::size_t small_entries = static_cast<std::size_t>(kDirectSamples) * kSmallLanes;
  tab.small_fx.assign(small_entries, 0.0);
  tab.small_fy.assign(small_entries, 0.0);
  tab.small_index.assign(small_entries, 0);
  tab.small_fx32.assign(small_entries, 0);
  tab.small_fy32.assign(small_entries, 0);
  tab.small_index32.assign(small_entries, 0);
  for (int w = 1; w <= kDirectSamples; ++w) {
    const std::size_t first = static_cast<std::size_t>(w - 1) * kSmallLanes;
    for (int k = 0; k < kDirectSamples; ++k) {
      const int pixel = k / num_samples, s = k % num_samples;
      const int col = pixel % w, row = pixel / w;
      tab.small_fx[first + k] =
          static_cast<double>(SampleToFixed(col, (*context.sample_x)[s], bits));
      tab.small_fy[first + k] =
          static_cast<double>(SampleToFixed(row, (*context.sample_y)[s], bits));
      tab.small_index[first + k] =
          (static_cast<std::int64_t>(row) * context.width + col) * num_samples + s;
      // Offsets below 2^20, indices below 16 rows of 65536 pixels of 64
      // samples (2^26): exact in int32.
      tab.small_fx32[first + k] = static_cast<std::int32_t>(tab.small_fx[first + k]);
      tab.small_fy32[first + k] = static_cast<std::int32_t>(tab.small_fy[first + k]);
      tab.small_index32[first + k] = static_cast<std::int32_t>(tab.small_index[first + k]);
    }
  }
  return tab;
}

BlockClass ClassifyBlock(const RasterTriangle& t, int bits, const SampleBounds& bounds,
                         const PixelRect& block) {
  const std::int64_t sx_lo = SampleToFixed(block.x0, bounds.ox_min, bits);
  const std::int64_t sx_hi = SampleToFixed(block.x1, bounds.ox_max, bits);
  const std::int64_t sy_lo = SampleToFixed(block.y0, bounds.oy_min, bits);
  const std::int64_t sy_hi = SampleToFixed(block.y1, bounds.oy_max, bits);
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

float NearestBlockDepth(const RasterTriangle& t, int bits, const SampleBounds& bounds,
                        const PixelRect& block, DepthFormat format) {
  // Exact: a power of two, and conversions of |fixed| < 2^30.
  const double unit = 1.0 / static_cast<double>(std::int64_t{1} << bits);
  const double xs[2] = {static_cast<double>(SampleToFixed(block.x0, bounds.ox_min, bits)) * unit,
                        static_cast<double>(SampleToFixed(block.x1, bounds.ox_max, bits)) * unit};
  const double ys[2] = {static_cast<double>(SampleToFixed(block.y0, bounds.oy_min, bits)) * unit,
                        static_cast<double>(SampleToFixed(block.y1, bounds.oy_max, bits)) * unit};
  const DepthPlane& p = t.depth;
  const bool reversed = format == DepthFormat::kF32Reversed;
  double nearest = reversed ? -HUGE_VAL : HUGE_VAL;
  double scale = std::fabs(p.d0);
  for (double x : xs) {
    for (double y : ys) {
      const double d = p.Evaluate(x, y);
      nearest = reversed ? std::max(nearest, d) : std::min(nearest, d);
      scale = std::max(
          scale, std::fabs(p.d0) + std::fabs((x - p.x0) * p.ddx) + std::fabs((y - p.y0) * p.ddy));
    }
  }
  // Evaluate() rounds 5 times (two subtractions, two products, two sums
  // minus one): each value is within 5 u · scale + O(u²) of the exact plane,
  // u = 2^-53, at a sample and at a corner alike. 2^-48 · scale (= 32 u ·
  // scale) covers both with room to spare.
  const double margin = scale * 0x1p-48;
  nearest = reversed ? nearest + margin : nearest - margin;
  return StoreDepth(format, std::clamp(nearest, 0.0, 1.0));
}

float FastNearestDepth(float z0, float dz1, float dz2, DepthFormat format) {
  // The fast value is the fp32 evaluation of Y = z0 + λ1·dz1 + λ2·dz2, a
  // convex combination of y = (z0, z0 + dz1, z0 + dz2) at a covered sample.
  // Each weight is λ(1 + θ), |θ| <= 3u, and the products, their sum and the
  // last addition round once each: |fast - Y| <= u·(M + 5Δ) + O(u²), M the
  // largest |y_k|, Δ the largest |dz_k|, u = 2^-24. Twice that holds the
  // second-order terms and the double roundings here.
  const double y[3] = {z0, static_cast<double>(z0) + dz1, static_cast<double>(z0) + dz2};
  const double m = std::max({std::fabs(y[0]), std::fabs(y[1]), std::fabs(y[2])});
  const double delta =
      std::max(std::fabs(static_cast<double>(dz1)), std::fabs(static_cast<double>(dz2)));
  const double margin = (2.0 * m + 10.0 * delta) * 0x1p-24;
  const double nearest = format == DepthFormat::kF32Reversed
                             ? std::max({y[0], y[1], y[2]}) + margin
                             : std::min({y[0], y[1], y[2]}) - margin;
  return StoreDepth(format, std::clamp(nearest, 0.0, 1.0));
}

BlockClass ClassifyBlock(const RasterTriangle& t, const SampleContext& context, int bx0, int bx1,
                         int by0, int by1) {
  return ClassifyBlock(t, context.subpixel_bits, MakeSampleBounds(context),
                       PixelRect{bx0, bx1, by0, by1});
}

}  // namespace tessera::raster::detail
