// The A-buffer's lane kernels (detail/abuffer.h), written once against
// Highway and compiled for every x86 target: coverage masks (per pixel, the
// three edge values at its origin broadcast and added to the per-sample
// offsets of MaskTable, integer lanes compared and packed into one mask
// word), per-sample depths in SampleDepth's double operations, the fast tile
// path's fused opaque kernel and its fragments' barycentrics (its fused
// transparent kernel is abuffer_front_simd.cpp's). Every target equals the
// scalar references of abuffer_reference.cpp.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "raster/abuffer_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>

#include "raster/detail/abuffer.h"
#include "raster/detail/abuffer_lanes-inl.h"
#include "raster/detail/abuffer_order.h"
#include "raster/detail/fixed.h"
#include "raster/detail/simd.h"

HWY_BEFORE_NAMESPACE();
namespace tessera::raster::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void CoverageMaskRowSimd(const MaskRow& row, std::uint64_t* masks) {
  const RasterTriangle& t = *row.triangle;
  const MaskTable& table = *row.table;
  const int bits = row.subpixel_bits;
  const std::size_t samples = static_cast<std::size_t>(table.samples);
  const std::uint64_t keep = samples >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << samples) - 1;
  std::int64_t at[3], step[3];
  for (int e = 0; e < 3; ++e) {
    at[e] = EvaluateEdge(t.edges[e], std::int64_t{row.x0} << bits, std::int64_t{row.py} << bits);
    step[e] = -t.edges[e].dy * (std::int64_t{1} << bits);  // one pixel to the right
  }
  for (int px = row.x0; px <= row.x1; ++px) {
    masks[px - row.x0] = EdgeMask(table, samples, at) & keep;
    for (int e = 0; e < 3; ++e) at[e] += step[e];
  }
}

using DU = hn::Rebind<std::uint32_t, DD>;

// The float depths of lanes k .. k + lanes of the pixel (DepthPixel's
// formula; std::clamp's comparisons, so that even a NaN passes alike).
HWY_INLINE hn::Vec<DF> LaneDepths(const DepthPixel& p, std::size_t k) {
  const DD dd;
  const DF df;
  const DepthPlane& plane = *p.plane;
  const auto x = hn::Add(hn::Set(dd, static_cast<double>(p.px)), hn::LoadU(dd, p.offsets->x.data() + k));
  const auto y = hn::Add(hn::Set(dd, static_cast<double>(p.py)), hn::LoadU(dd, p.offsets->y.data() + k));
  const auto gx = hn::Mul(hn::Sub(x, hn::Set(dd, plane.x0)), hn::Set(dd, plane.ddx));
  const auto gy = hn::Mul(hn::Sub(y, hn::Set(dd, plane.y0)), hn::Set(dd, plane.ddy));
  auto d = hn::Add(hn::Set(dd, plane.d0), hn::Add(gx, gy));
  const auto zero = hn::Zero(dd), one = hn::Set(dd, 1.0);
  d = hn::IfThenElse(hn::Lt(d, zero), zero, hn::IfThenElse(hn::Lt(one, d), one, d));
  return hn::DemoteTo(df, d);
}

// The front test of lane group k of a pixel: covered samples whose depth d
// is strictly nearer than the opaque depth o go into `front` (and their
// depths into the running minimum `lo` and maximum `hi`; masked-off lanes
// hold infinities, which never win over a non-empty front since the depths
// are clamped to [0, 1]), covered ones neither nearer nor farther (equal,
// NaN) into `undecided`.
HWY_INLINE void FrontLanes(bool reversed, hn::Mask<DF> covered, hn::Vec<DF> d, hn::Vec<DF> o,
                           std::size_t k, std::uint64_t& front, std::uint64_t& undecided,
                           hn::Vec<DF>& lo, hn::Vec<DF>& hi) {
  const DF df;
  const auto closer = hn::And(covered, reversed ? hn::Gt(d, o) : hn::Lt(d, o));
  const auto farther = reversed ? hn::Gt(o, d) : hn::Lt(o, d);
  const auto open = hn::AndNot(hn::Or(closer, farther), covered);
  std::uint8_t packed[8] = {};  // at most 8 lanes: the first byte holds them
  hn::StoreMaskBits(df, closer, packed);
  front |= static_cast<std::uint64_t>(packed[0]) << k;
  hn::StoreMaskBits(df, open, packed);
  undecided |= static_cast<std::uint64_t>(packed[0]) << k;
  lo = hn::Min(lo, hn::IfThenElse(closer, d, hn::Set(df, HUGE_VALF)));
  hi = hn::Max(hi, hn::IfThenElse(closer, d, hn::Set(df, -HUGE_VALF)));
}

void DepthTestSimd(const DepthPixel& p, float* depth, std::uint32_t* owner) {
  const DD dd;
  const DF df;
  const DU du;
  const std::size_t lanes = hn::Lanes(dd);
  const std::size_t samples = static_cast<std::size_t>(p.offsets->samples);
  const std::uint64_t lane_bits = lanes >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << lanes) - 1;
  const auto id = hn::Set(du, p.id);
  for (std::size_t k = 0; k < samples; k += lanes) {
    // At most 8 lanes: one byte of the mask holds them.
    const std::uint8_t bits = static_cast<std::uint8_t>((p.mask >> k) & lane_bits);
    if (bits == 0) continue;
    const auto covered = hn::LoadMaskBits(df, &bits);
    const auto d = LaneDepths(p, k);
    const auto stored = hn::LoadU(df, depth + k);
    const auto closer = p.reversed ? hn::Gt(d, stored) : hn::Lt(d, stored);
    const auto pass = hn::And(covered, closer);
    hn::StoreU(hn::IfThenElse(pass, d, stored), df, depth + k);
    hn::StoreU(hn::IfThenElse(hn::RebindMask(du, pass), id, hn::LoadU(du, owner + k)), du,
               owner + k);
  }
}

void DepthsSimd(const DepthPixel& p, float* out) {
  const DD dd;
  const DF df;
  const std::size_t lanes = hn::Lanes(dd);
  const std::size_t samples = static_cast<std::size_t>(p.offsets->samples);
  for (std::size_t k = 0; k < samples; k += lanes) hn::StoreU(LaneDepths(p, k), df, out + k);
}

void FrontSamplesSimd(const DepthPixel& p, const float* opaque, FrontSamples& out) {
  const DD dd;
  const DF df;
  const std::size_t lanes = hn::Lanes(dd);
  const std::size_t samples = static_cast<std::size_t>(p.offsets->samples);
  const std::uint64_t lane_bits = lanes >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << lanes) - 1;
  // Masked-off lanes hold infinities, which never win a min or max over a
  // non-empty front (the depths are clamped to [0, 1]).
  const auto inf = hn::Set(df, HUGE_VALF), minus_inf = hn::Set(df, -HUGE_VALF);
  auto lo = inf, hi = minus_inf;
  std::uint64_t front = 0, undecided = 0;
  for (std::size_t k = 0; k < samples; k += lanes) {
    // At most 8 lanes: one byte of the mask holds them.
    const std::uint8_t bits = static_cast<std::uint8_t>((p.mask >> k) & lane_bits);
    if (bits == 0) continue;
    const auto covered = hn::LoadMaskBits(df, &bits);
    const auto d = LaneDepths(p, k);
    FrontLanes(p.reversed, covered, d, hn::LoadU(df, opaque + k), k, front, undecided, lo, hi);
  }
  alignas(64) float lo_lanes[8], hi_lanes[8];
  hn::Store(lo, df, lo_lanes);
  hn::Store(hi, df, hi_lanes);
  float low = lo_lanes[0], high = hi_lanes[0];
  for (std::size_t i = 1; i < lanes; ++i) {
    low = std::min(low, lo_lanes[i]);
    high = std::max(high, hi_lanes[i]);
  }
  out.front = front;
  out.undecided = undecided;
  out.nearest = p.reversed ? high : low;
  out.farthest = p.reversed ? low : high;
}

// MaskRow's kernel and DepthTestSimd fused over a rectangle: the int64
// coverage lanes and the double depth lanes are as many, so one lane group
// of samples goes from its mask straight to its depth test, and a triangle
// of a few pixels costs one call instead of one per row and per pixel.
// FillMaskTable's table comes from double lanes: its terms dx·oy and dy·ox
// are below 2^47 in magnitude (MaskTable) and their sum with the bias below
// 2^49, all exact in a double, so the conversion back gives the same int64.
// The edge values step exactly (int64) from pixel to pixel and row to row,
// and the plane's y term is computed once per row.
template <bool kReversed, int kSamples>
HWY_INLINE void OpaqueRectImpl(const OpaqueRect& r) {
  const DI di;
  const DD dd;
  const DF df;
  const DU du;
  const std::size_t lanes = hn::Lanes(di);
  const RasterTriangle& t = *r.triangle;
  const SampleOffsets& offsets = *r.offsets;
  const DepthPlane& plane = t.depth;
  const std::size_t samples = kSamples != 0 ? static_cast<std::size_t>(kSamples)
                                            : static_cast<std::size_t>(offsets.samples);
  const int bits = r.subpixel_bits;
  alignas(64) std::int64_t table[3][MaskTable::kPadded];
  if (!r.full) {
    const auto to_fixed = hn::Set(dd, std::ldexp(1.0, bits));  // pixels to sub-pixel units, exact
    for (std::size_t k = 0; k < samples; k += lanes) {
      const auto ox = hn::Mul(hn::LoadU(dd, offsets.x.data() + k), to_fixed);
      const auto oy = hn::Mul(hn::LoadU(dd, offsets.y.data() + k), to_fixed);
      for (int e = 0; e < 3; ++e) {
        const Edge& edge = t.edges[e];
        const auto dx = hn::Set(dd, static_cast<double>(edge.dx));
        const auto dy = hn::Set(dd, static_cast<double>(edge.dy));
        const auto bias = hn::Set(dd, static_cast<double>(edge.bias));
        const auto offset = hn::Add(hn::Sub(hn::Mul(dx, oy), hn::Mul(dy, ox)), bias);
        hn::Store(hn::ConvertTo(di, offset), di, table[e] + k);
      }
    }
  }
  std::int64_t row_at[3], step_x[3], step_y[3];
  for (int e = 0; e < 3; ++e) {
    row_at[e] = EvaluateEdge(t.edges[e], std::int64_t{r.x0} << bits, std::int64_t{r.y0} << bits);
    step_x[e] = -t.edges[e].dy * (std::int64_t{1} << bits);  // one pixel to the right
    step_y[e] = t.edges[e].dx * (std::int64_t{1} << bits);   // one pixel down
  }
  const auto minus_one = hn::Set(di, -1);  // x >= 0 as x > -1: int64 has Gt, not Ge
  const auto id = hn::Set(du, r.id);
  const auto x0 = hn::Set(dd, plane.x0), ddx = hn::Set(dd, plane.ddx), d0 = hn::Set(dd, plane.d0);
  const auto y0 = hn::Set(dd, plane.y0), ddy = hn::Set(dd, plane.ddy);
  const auto zero = hn::Zero(dd), one = hn::Set(dd, 1.0);
  alignas(64) double gy[MaskTable::kPadded];
  for (int py = r.y0; py <= r.y1; ++py) {
    // LaneDepths' (y - y0)·ddy of the row's samples.
    const auto vy = hn::Set(dd, static_cast<double>(py));
    for (std::size_t k = 0; k < samples; k += lanes) {
      hn::Store(hn::Mul(hn::Sub(hn::Add(vy, hn::LoadU(dd, offsets.y.data() + k)), y0), ddy), dd,
                gy + k);
    }
    std::int64_t at[3] = {row_at[0], row_at[1], row_at[2]};
    for (int e = 0; e < 3; ++e) row_at[e] += step_y[e];
    float* depth = r.depth + static_cast<std::size_t>(py - r.y0) * r.row_stride;
    std::uint32_t* owner = r.owner + static_cast<std::size_t>(py - r.y0) * r.row_stride;
    for (int px = r.x0; px <= r.x1; ++px, depth += samples, owner += samples) {
      const auto v0 = hn::Set(di, at[0]);
      const auto v1 = hn::Set(di, at[1]);
      const auto v2 = hn::Set(di, at[2]);
      for (int e = 0; e < 3; ++e) at[e] += step_x[e];
      const auto vx = hn::Set(dd, static_cast<double>(px));
      for (std::size_t k = 0; k < samples; k += lanes) {
        auto m = hn::FirstN(di, samples - k);
        if (!r.full) {
          m = hn::And(m, hn::Gt(hn::Add(v0, hn::Load(di, table[0] + k)), minus_one));
          m = hn::And(m, hn::Gt(hn::Add(v1, hn::Load(di, table[1] + k)), minus_one));
          m = hn::And(m, hn::Gt(hn::Add(v2, hn::Load(di, table[2] + k)), minus_one));
        }
        // No branch on an empty lane group: whether a pixel-sized
        // triangle covers one is a coin toss for the branch predictor, and
        // the blends below store an uncovered group back unchanged.
        // At most 8 lanes: one byte holds the mask.
        std::uint8_t packed[8] = {};
        hn::StoreMaskBits(di, m, packed);
        const auto covered = hn::LoadMaskBits(df, packed);
        // LaneDepths' operations in its order, with the row's y term.
        const auto gx = hn::Mul(hn::Sub(hn::Add(vx, hn::LoadU(dd, offsets.x.data() + k)), x0), ddx);
        auto plane_d = hn::Add(d0, hn::Add(gx, hn::Load(dd, gy + k)));
        plane_d = hn::IfThenElse(hn::Lt(plane_d, zero), zero,
                                 hn::IfThenElse(hn::Lt(one, plane_d), one, plane_d));
        const auto d = hn::DemoteTo(df, plane_d);
        const auto stored = hn::LoadU(df, depth + k);
        const auto closer = kReversed ? hn::Gt(d, stored) : hn::Lt(d, stored);
        const auto pass = hn::And(covered, closer);
        hn::StoreU(hn::IfThenElse(pass, d, stored), df, depth + k);
        hn::StoreU(hn::IfThenElse(hn::RebindMask(du, pass), id, hn::LoadU(du, owner + k)), du,
                   owner + k);
      }
    }
  }
}

// The common patterns with their lane groups unrolled at compile time.
template <bool kReversed>
HWY_INLINE void OpaqueRectOfOrder(const OpaqueRect& r) {
  switch (r.offsets->samples) {
    case 4:
      return OpaqueRectImpl<kReversed, 4>(r);
    case 8:
      return OpaqueRectImpl<kReversed, 8>(r);
    case 16:
      return OpaqueRectImpl<kReversed, 16>(r);
    default:
      return OpaqueRectImpl<kReversed, 0>(r);
  }
}

void OpaqueRectSimd(const OpaqueRect& r) {
  if (r.reversed) {
    OpaqueRectOfOrder<true>(r);
  } else {
    OpaqueRectOfOrder<false>(r);
  }
}

// Whether samples [first, first + lanes) of list f[0, n) may hold a
// crossing (CrossingRow): a lane keeps the farthest end of the earlier
// fragments covering its sample, +inf while there is none, so that a
// fragment whose nearest depth is +inf (or a NaN anywhere) may be named
// without crossing; the caller asks IsCrossingList of the few named. Under
// kReversed nearer is larger, so the farthest end is the least depth_far;
// otherwise every depth is negated, which mirrors the comparisons exactly.
using DS = hn::ScalableTag<float>;  // the crossing test's lanes: one per sample

template <bool kReversed>
HWY_INLINE bool MayCross(const Fragment* f, std::size_t n, int first) {
  const DS df;
  const hn::RebindToUnsigned<DS> du;
  const auto lane_bit = hn::Shl(hn::Set(du, 1u), hn::Iota(du, 0));
  auto farthest = hn::Set(df, std::numeric_limits<float>::infinity());
  auto hit = hn::FirstN(df, 0);
  for (std::size_t j = 0; j < n; ++j) {
    hn::Mask<DS> covers;
    if constexpr (hn::MaxLanes(DS()) >= 8) {  // whole bytes of the word: one mask load
      const auto* bytes = reinterpret_cast<const std::uint8_t*>(&f[j].coverage);
      covers = hn::LoadMaskBits(df, bytes + first / 8);
    } else {
      const auto bits = static_cast<std::uint32_t>(f[j].coverage >> first);
      covers = hn::RebindMask(df, hn::TestBit(hn::Set(du, bits), lane_bit));
    }
    const auto nearest = hn::Set(df, kReversed ? f[j].depth : -f[j].depth);
    const auto far = hn::Set(df, kReversed ? f[j].depth_far : -f[j].depth_far);
    hit = hn::Or(hit, hn::And(covers, hn::Le(farthest, nearest)));
    farthest = hn::IfThenElse(covers, hn::Min(farthest, far), farthest);
  }
  return !hn::AllFalse(df, hit);
}

template <bool kReversed>
HWY_INLINE void CrossingRowOfOrder(const CrossingRow& row) {
  const int lanes = static_cast<int>(hn::Lanes(DS()));
  for (int k = 0; k < row.count; ++k) {
    const Fragment* f = row.lists[k].slots;
    const auto n = static_cast<std::size_t>(row.lists[k].count);
    if (n < 2) continue;
    bool named = false;
    for (int first = 0; first < row.samples && !named; first += lanes) {
      named = MayCross<kReversed>(f, n, first);
    }
    if (named && IsCrossingList<kReversed>(f, n)) row.flags[k] |= kListCrossing;
  }
}

void CrossingRowSimd(const CrossingRow& row) {
  if (row.reversed) {
    CrossingRowOfOrder<true>(row);
  } else {
    CrossingRowOfOrder<false>(row);
  }
}

std::int64_t MaskCompiledTarget() { return HWY_TARGET; }

}  // namespace HWY_NAMESPACE
}  // namespace tessera::raster::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace tessera::raster::detail {

HWY_EXPORT(CoverageMaskRowSimd);
HWY_EXPORT(MaskCompiledTarget);
HWY_EXPORT(DepthTestSimd);
HWY_EXPORT(DepthsSimd);
HWY_EXPORT(FrontSamplesSimd);
HWY_EXPORT(OpaqueRectSimd);
HWY_EXPORT(CrossingRowSimd);

MaskKernel ChooseMaskKernel(std::int64_t target, const std::string& where) {
  const std::size_t index = TableIndex(target);
  if (HWY_DISPATCH_TABLE(CoverageMaskRowSimd)[index] == nullptr ||
      HWY_DISPATCH_TABLE(MaskCompiledTarget)[index]() != target) {
    Fail(where, std::string("the coverage-mask kernel has no code for SIMD target ") +
                    hwy::TargetName(target));
  }
  return MaskKernel{HWY_DISPATCH_TABLE(CoverageMaskRowSimd)[index],
                    std::string(ToString(IsaOfTarget(target)))};
}

DepthKernel ChooseDepthKernel(std::int64_t target, const std::string& where) {
  const std::size_t index = TableIndex(target);
  if (HWY_DISPATCH_TABLE(DepthTestSimd)[index] == nullptr ||
      HWY_DISPATCH_TABLE(MaskCompiledTarget)[index]() != target) {
    Fail(where, std::string("the A-buffer depth kernel has no code for SIMD target ") +
                    hwy::TargetName(target));
  }
  return DepthKernel{
      HWY_DISPATCH_TABLE(DepthTestSimd)[index],    HWY_DISPATCH_TABLE(DepthsSimd)[index],
      HWY_DISPATCH_TABLE(FrontSamplesSimd)[index], ChooseFrontBlockKernel(target, where),
      HWY_DISPATCH_TABLE(OpaqueRectSimd)[index],   HWY_DISPATCH_TABLE(CrossingRowSimd)[index]};
}

void FillSampleOffsets(const SampleContext& context, SampleOffsets& offsets) {
  const double unit = std::ldexp(1.0, -context.subpixel_bits);
  offsets.samples = static_cast<int>(context.sample_x->size());
  if (offsets.samples == 0) return;
  offsets.x.fill(0.0);
  offsets.y.fill(0.0);
  offsets.reach_x = offsets.reach_y = 0;
  for (int s = 0; s < offsets.samples; ++s) {
    const std::int64_t x = (*context.sample_x)[s], y = (*context.sample_y)[s];
    offsets.x[s] = static_cast<double>(x) * unit;
    offsets.y[s] = static_cast<double>(y) * unit;
    offsets.reach_x = std::max(offsets.reach_x, x < 0 ? -x : x);
    offsets.reach_y = std::max(offsets.reach_y, y < 0 ? -y : y);
  }
  // Below 2^bits <= 2^16 in magnitude (MaskTable): int32 holds them.
  const int lanes = std::min(std::max(offsets.samples, 16), kMaxFragmentSamples);
  for (int j = 0; j < lanes; ++j) {
    const int s = j % offsets.samples;
    offsets.lane_x[j] = static_cast<std::int32_t>((*context.sample_x)[s]);
    offsets.lane_y[j] = static_cast<std::int32_t>((*context.sample_y)[s]);
    offsets.lane_pixel[j] = j / offsets.samples;
  }
}

void FillMaskTable(const RasterTriangle& t, const SampleContext& context, MaskTable& table) {
  const int samples = static_cast<int>(context.sample_x->size());
  table.samples = samples;
  for (int e = 0; e < 3; ++e) {
    const Edge& edge = t.edges[e];
    for (int s = 0; s < samples; ++s) {
      table.offset[e][s] =
          edge.dx * (*context.sample_y)[s] - edge.dy * (*context.sample_x)[s] + edge.bias;
    }
  }
}

}  // namespace tessera::raster::detail
#endif  // HWY_ONCE
