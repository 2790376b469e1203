// The fast contract's row kernel in int32 lanes, included by simd.cpp once
// per Highway target (the -inl.h pattern of Highway's skeleton). A triangle
// whose edge values at every sample of its box fit int32 is scanned row by
// row over its box: each lane's edge value is the row start's exact value
// plus dx·oy - dy·ox for its offset from the row's first pixel origin, in
// wrapping int32 arithmetic, which ends at the exact value because that
// value fits; the depth is FastSampleDepth's (an int32 converts to the same
// float as through double); the row's depths and ids are tested and written
// with hardware-masked loads and stores. Only AVX2 and AVX-512 have those,
// so other targets keep the int64 kernels (the same bits either way).
#if defined(TESSERA_RASTER_DETAIL_ROWS32_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef TESSERA_RASTER_DETAIL_ROWS32_INL_H_
#undef TESSERA_RASTER_DETAIL_ROWS32_INL_H_
#else
#define TESSERA_RASTER_DETAIL_ROWS32_INL_H_
#endif

#include <hwy/highway.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstdlib>

#include "raster/detail/fixed.h"
#include "raster/detail/tiled.h"

HWY_BEFORE_NAMESPACE();
namespace tessera::raster::detail {
namespace HWY_NAMESPACE {

#if HWY_TARGET <= HWY_AVX2
inline constexpr bool kHaveRows32 = true;
#else
inline constexpr bool kHaveRows32 = false;
#endif

// A cheap sufficient test for EdgesFitInt32: a sample of the box lies less
// than the triangle's extent M (fixed point, the largest side of its
// bounding box) plus a pixel from any vertex, and |dx|, |dy| <= M, so every
// edge value is below 2 (M + 2^bits)^2 in magnitude, within int32 when
// M + 2^bits < 2^15.
inline bool SmallExtentFitsInt32(const RasterTriangle& t, int bits) {
  std::int64_t extent = 0;
  for (const Edge& e : t.edges) extent = std::max({extent, std::abs(e.dx), std::abs(e.dy)});
  return ExtentBelow15Bits(extent, bits);
}

// Whether every edge value (with its bias) at the samples of `box` lies in
// [-(2^31 - 2), 2^31 - 2]: the edge functions are affine, so their extremes
// over the box of sample positions are at its corners, which lie inside the
// viewport (exact in int64).
inline bool EdgesFitInt32(const RasterTriangle& t, int bits, const SampleBounds& b,
                          const PixelRect& box) {
  if (SmallExtentFitsInt32(t, bits)) return true;
  constexpr std::int64_t kLimit = (std::int64_t{1} << 31) - 2;
  const std::int64_t xs[2] = {SampleToFixed(box.x0, b.ox_min, bits),
                              SampleToFixed(box.x1, b.ox_max, bits)};
  const std::int64_t ys[2] = {SampleToFixed(box.y0, b.oy_min, bits),
                              SampleToFixed(box.y1, b.oy_max, bits)};
  for (const Edge& e : t.edges) {
    for (const std::int64_t x : xs) {
      for (const std::int64_t y : ys) {
        const std::int64_t v = EvaluateEdge(e, x, y);
        if (v > kLimit || v < -kLimit) return false;
      }
    }
  }
  return true;
}

namespace hn = hwy::HWY_NAMESPACE;
using D32 = hn::ScalableTag<std::int32_t>;
using DF32 = hn::Rebind<float, D32>;
using DU32 = hn::Rebind<std::uint32_t, D32>;

// The per-triangle vectors of the int32 kernels: the edges' dx, dy (|dx|,
// |dy| < 2^31, fixed.h: exact as int32) and coverage thresholds (e + bias
// >= 0 is e > -1 - bias; no overflow, |e| <= 2^31 - 2), and the fast terms.
struct Int32Triangle {
  hn::Vec<D32> dx[3], dy[3], threshold[3];
  hn::Vec<DF32> z0, dz1, dz2, area;
};

inline Int32Triangle MakeInt32Triangle(const RasterTriangle& t) {
  const D32 di;
  const DF32 df;
  Int32Triangle l;
  for (int j = 0; j < 3; ++j) {
    const Edge& e = t.edges[j];
    l.dx[j] = hn::Set(di, static_cast<std::int32_t>(e.dx));
    l.dy[j] = hn::Set(di, static_cast<std::int32_t>(e.dy));
    l.threshold[j] = hn::Set(di, static_cast<std::int32_t>(-1 - e.bias));
  }
  l.z0 = hn::Set(df, t.fast.z0);
  l.dz1 = hn::Set(df, t.fast.dz1);
  l.dz2 = hn::Set(df, t.fast.dz2);
  l.area = hn::Set(df, t.fast.twice_area);
  return l;
}

// The lanes whose edge values e (exact, from wrapping sums) cover, within
// the first n lanes.
inline hn::Mask<D32> Covered32(const Int32Triangle& l, const hn::Vec<D32> e[3], std::size_t n) {
  auto m = hn::FirstN(D32(), n);
  for (int j = 0; j < 3; ++j) m = hn::And(m, hn::Gt(e[j], l.threshold[j]));
  return m;
}

// FastSampleDepth in fp32 lanes from the int32 edge values, clamped.
inline hn::Vec<DF32> FastDepth32(const Int32Triangle& l, const hn::Vec<D32> e[3]) {
  const DF32 df;
  const auto w1 = hn::Div(hn::ConvertTo(df, e[1]), l.area);
  const auto w2 = hn::Div(hn::ConvertTo(df, e[2]), l.area);
  const auto z = hn::Add(l.z0, hn::Add(hn::Mul(w1, l.dz1), hn::Mul(w2, l.dz2)));
  const auto zero = hn::Zero(df), one = hn::Set(df, 1.0f);
  return hn::IfThenElse(hn::Lt(z, zero), zero, hn::IfThenElse(hn::Lt(one, z), one, z));
}

// The rows of `box` (at most kRows32Px pixels wide, edges fitting int32,
// fast terms finite, a float depth format): returns the samples written.
// `nearest` is FastNearestDepth of the triangle: covered lanes whose stored
// depth is not farther than it fail the depth test whatever their depth, so
// a row with no other covered lane skips its depth (two divisions per
// vector, the kernel's largest cost) and writes nothing, as it would have.
// Returns the samples written; counts those vectors in `behind`.
inline std::int64_t RasterizeRows32(const RasterTriangle& t, std::uint32_t mesh_id,
                                    const TileInput& input, const PixelRect& box, float nearest,
                                    std::int64_t& behind) {
  const D32 di;
  const DF32 df;
  const DU32 du;
  const SampleContext& context = *input.context;
  const TileTables& tab = *input.tables;
  VisibilityBuffer& vis = *input.visibility;
  const int bits = context.subpixel_bits;
  const std::size_t count = static_cast<std::size_t>(box.x1 - box.x0 + 1) * tab.num_samples;
  const std::size_t lanes = hn::Lanes(di);
  const Int32Triangle l = MakeInt32Triangle(t);
  std::int64_t row_e[3], step[3];
  for (int j = 0; j < 3; ++j) {
    row_e[j] = EvaluateEdge(t.edges[j], std::int64_t{box.x0} << bits, std::int64_t{box.y0} << bits);
    step[j] = t.edges[j].dx * (std::int64_t{1} << bits);
  }
  // The lanes' offsets dx·oy - dy·ox from the row's first pixel origin: the
  // same on every row, computed once when a row fits one vector (the usual
  // case).
  const auto offset = [&](int j, std::size_t k) {
    return hn::Sub(hn::Mul(l.dx[j], hn::LoadU(di, tab.lane_oy.data() + k)),
                   hn::Mul(l.dy[j], hn::LoadU(di, tab.lane_ox.data() + k)));
  };
  const bool one_vector = count <= lanes;
  hn::Vec<D32> row_off[3];
  if (one_vector) {
    for (int j = 0; j < 3; ++j) row_off[j] = offset(j, 0);
  }
  const bool reversed = tab.format == DepthFormat::kF32Reversed;
  const auto id = hn::Set(du, mesh_id), prim = hn::Set(du, t.prim);
  const auto near = hn::Set(df, nearest);
  std::int64_t written = 0;
  for (int py = box.y0; py <= box.y1; ++py) {
    const std::size_t base =
        (static_cast<std::size_t>(py) * context.width + box.x0) * tab.num_samples;
    for (std::size_t k = 0; k < count; k += lanes) {
      hn::Vec<D32> e[3];
      for (int j = 0; j < 3; ++j) {
        // Wraps modulo 2^32 on the way; the sum is the exact edge value.
        e[j] = hn::Add(hn::Set(di, static_cast<std::int32_t>(row_e[j])),
                       one_vector ? row_off[j] : offset(j, k));
      }
      const auto m = Covered32(l, e, count - k);
      if (hn::AllFalse(di, m)) continue;
      auto mf = hn::RebindMask(df, m);
      hn::Vec<DF32> z;
      if (context.depth_test) {
        const auto old = hn::MaskedLoad(mf, df, vis.depth.data() + base + k);
        mf = hn::And(mf, reversed ? hn::Gt(near, old) : hn::Lt(near, old));
        if (hn::AllFalse(df, mf)) {
          ++behind;
          continue;
        }
        z = FastDepth32(l, e);
        mf = hn::And(mf, reversed ? hn::Gt(z, old) : hn::Lt(z, old));
        if (hn::AllFalse(df, mf)) continue;
      } else {
        z = FastDepth32(l, e);
      }
      hn::BlendedStore(z, mf, df, vis.depth.data() + base + k);
      const auto mu = hn::RebindMask(du, mf);
      hn::BlendedStore(id, mu, du, vis.mesh_id.data() + base + k);
      hn::BlendedStore(prim, mu, du, vis.prim_id.data() + base + k);
      written += static_cast<std::int64_t>(hn::CountTrue(df, mf));
    }
    for (int j = 0; j < 3; ++j) row_e[j] += step[j];
  }
  return written;
}

// The small-triangle path in int32 lanes (the box's at most kDirectSamples
// samples in one vector on AVX-512): edge values as RasterizeRows32's, from
// the box's origin and the per-frame int32 offsets of the small path; the
// covered lanes are then depth-tested and written one by one (a box's
// samples are not contiguous). Needs SmallExtentFitsInt32, finite fast
// terms and a float depth format.
inline std::int64_t RasterizeSmall32(const RasterTriangle& t, std::uint32_t mesh_id,
                                     const TileInput& input, const PixelRect& box) {
  const D32 di;
  const DF32 df;
  const SampleContext& context = *input.context;
  const TileTables& tab = *input.tables;
  VisibilityBuffer& vis = *input.visibility;
  const int bits = context.subpixel_bits;
  const SmallBox small = MakeSmallBox(box, context.width, tab.num_samples);
  const std::size_t n = small.n, first = small.first, base = small.base;
  const Int32Triangle l = MakeInt32Triangle(t);
  hn::Vec<D32> origin[3];
  for (int j = 0; j < 3; ++j) {
    // Truncated: the sums below wrap back to the exact values, which fit.
    origin[j] = hn::Set(di, static_cast<std::int32_t>(EvaluateEdge(
                                t.edges[j], std::int64_t{box.x0} << bits,
                                std::int64_t{box.y0} << bits)));
  }
  const bool reversed = tab.format == DepthFormat::kF32Reversed;
  const std::size_t lanes = hn::Lanes(di);
  std::int64_t written = 0;
  for (std::size_t k = 0; k < n; k += lanes) {
    const auto fx = hn::LoadU(di, tab.small_fx32.data() + first + k);
    const auto fy = hn::LoadU(di, tab.small_fy32.data() + first + k);
    hn::Vec<D32> e[3];
    for (int j = 0; j < 3; ++j) {
      e[j] = hn::Add(origin[j], hn::Sub(hn::Mul(l.dx[j], fy), hn::Mul(l.dy[j], fx)));
    }
    const auto m = Covered32(l, e, n - k);
    if (hn::AllFalse(di, m)) continue;
    HWY_ALIGN float depth[kDirectSamples + kTableLanes32];
    hn::Store(FastDepth32(l, e), df, depth);
    std::uint8_t mask[8] = {};
    hn::StoreMaskBits(di, m, mask);
    const std::uint32_t covered = mask[0] | (std::uint32_t{mask[1]} << 8);
    for (std::uint32_t b = covered; b != 0; b &= b - 1) {
      const auto j = static_cast<std::size_t>(std::countr_zero(b));
      const std::size_t index = base + static_cast<std::size_t>(tab.small_index32[first + k + j]);
      if (context.depth_test &&
          !(reversed ? depth[j] > vis.depth[index] : depth[j] < vis.depth[index])) {
        continue;
      }
      vis.depth[index] = depth[j];
      vis.mesh_id[index] = mesh_id;
      vis.prim_id[index] = t.prim;
      ++written;
    }
  }
  return written;
}

}  // namespace HWY_NAMESPACE
}  // namespace tessera::raster::detail
HWY_AFTER_NAMESPACE();

#endif  // include guard
