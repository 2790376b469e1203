// The A-buffer's lane kernels (detail/abuffer.h), written once against
// Highway and compiled for every x86 target: coverage masks (per pixel, the
// three edge values at its origin broadcast and added to the per-sample
// offsets of MaskTable, integer lanes compared and packed into one mask
// word), per-sample depths in SampleDepth's double operations, and the fused
// kernels of the fast tile path. Every target equals the scalar references
// of abuffer_reference.cpp.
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
#include "raster/detail/fixed.h"
#include "raster/detail/simd.h"

HWY_BEFORE_NAMESPACE();
namespace tessera::raster::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using DI = hn::ScalableTag<std::int64_t>;

// The coverage bits of one pixel: the three edge values at its origin
// (`at`) plus the table's per-sample offsets, all three >= 0 exactly when
// their bitwise or is, tested as x > -1 (int64 has Gt, not Ge); bits past
// the pattern's samples are not cleared.
HWY_INLINE std::uint64_t EdgeMask(const MaskTable& table, std::size_t samples,
                                  const std::int64_t* at) {
  const DI di;
  const std::size_t lanes = hn::Lanes(di);
  const auto minus_one = hn::Set(di, -1);
  const auto v0 = hn::Set(di, at[0]);
  const auto v1 = hn::Set(di, at[1]);
  const auto v2 = hn::Set(di, at[2]);
  std::uint64_t mask = 0;
  for (std::size_t k = 0; k < samples; k += lanes) {
    const auto e0 = hn::Add(v0, hn::LoadU(di, table.offset[0].data() + k));
    const auto e1 = hn::Add(v1, hn::LoadU(di, table.offset[1].data() + k));
    const auto e2 = hn::Add(v2, hn::LoadU(di, table.offset[2].data() + k));
    const auto m = hn::Gt(hn::Or(hn::Or(e0, e1), e2), minus_one);
    std::uint8_t packed[8] = {};
    hn::StoreMaskBits(di, m, packed);
    // At most 8 lanes: the first byte holds them all.
    mask |= static_cast<std::uint64_t>(packed[0]) << k;
  }
  return mask;
}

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

using DD = hn::ScalableTag<double>;
using DF = hn::Rebind<float, DD>;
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

// The fused transparent kernel (FrontBlockFn): CoverageMaskRowSimd and
// FrontSamplesSimd over a block of pixels, the same bits and the same
// float depths, laid out for full vectors of float lanes (DW) and without
// branches that depend on coverage:
//  - a pattern narrower than a vector puts kPixels pixels of a row in one
//    (lane j: sample j % samples of the group's pixel j / samples), a wider
//    one takes `vectors` vectors per pixel;
//  - every pixel of the box is computed, covered or not, and written to
//    out[n] with n advanced by whether its mask is empty (whether a pixel
//    of a box half covered is covered is a coin toss for a predictor);
//  - coverage comes from int32 lanes (one vector per edge for 16 samples
//    on AVX-512, where int64 took two) when FrontBlockFitsInt32 proves them
//    exact, else from EdgeMask's int64 lanes, or is the full mask;
//  - the plane's x term per column and y term per row are computed once
//    per call and row (fixed patterns), so a pixel's depth is two adds, the
//    clamp and the demotion: DepthPixel's operations in its order.
// Nearest and farthest are reduced over each pixel's lanes, or over each
// run of `samples` lanes of a vector of several pixels.
#if HWY_TARGET == HWY_SCALAR
using DW = DF;  // one lane: a float vector is one double vector
constexpr std::size_t kHalves = 1;
#else
using DW = hn::ScalableTag<float>;
constexpr std::size_t kHalves = 2;
#endif
using DWI = hn::RebindToSigned<DW>;

enum class FrontCoverage { kFull, kInt32, kInt64 };

// The widest vector of int32 lanes this file is written for (AVX-512):
// MaskTable::lanes32 holds that many lanes at least.
constexpr std::size_t kMaxFloatLanes = 16;

// Lane i of a mask at bit i (on AVX-512 the mask register itself).
HWY_INLINE std::uint64_t MaskWord(hn::Mask<DW> m) {
#if HWY_TARGET <= HWY_AVX3
  return m.raw;
#else
  constexpr std::size_t kBytes = (hn::MaxLanes(DW()) + 7) / 8;
  std::uint8_t packed[8] = {};
  hn::StoreMaskBits(DW(), m, packed);
  std::uint64_t word = 0;
  for (std::size_t i = 0; i < kBytes; ++i) word |= std::uint64_t{packed[i]} << (8 * i);
  return word;
#endif
}

// The mask whose lane i is bit i of `word`.
HWY_INLINE hn::Mask<DW> WordMask(std::uint64_t word) {
  std::uint8_t packed[8];
  for (std::size_t i = 0; i < 8; ++i) packed[i] = static_cast<std::uint8_t>(word >> (8 * i));
  return hn::LoadMaskBits(DW(), packed);
}

// Every lane of each aligned run of kRun lanes (2, 4 or 8; blocks of 128
// bits hold 4) gets the run's minimum (kMin) or maximum.
// (One lane holds no runs.)
template <std::size_t kRun, bool kMin, class V>
HWY_INLINE V RunExtreme(V v) {
  static_assert(kRun == 2 || kRun == 4 || kRun == 8, "runs within two blocks");
#if HWY_TARGET != HWY_SCALAR
  const auto pick = [](V a, V b) { return kMin ? hn::Min(a, b) : hn::Max(a, b); };
  v = pick(v, hn::Shuffle2301(v));
  if constexpr (kRun >= 4) v = pick(v, hn::Shuffle1032(v));
  if constexpr (kRun >= 8) v = pick(v, hn::SwapAdjacentBlocks(v));
#endif
  return v;
}

// The float vector of two double vectors' depths (one on one lane).
HWY_INLINE hn::Vec<DW> JoinHalves(const hn::Vec<DF>* half) {
#if HWY_TARGET == HWY_SCALAR
  return half[0];
#else
  return hn::Combine(DW(), half[1], half[0]);
#endif
}

// The minimum of lo's lanes into *low and of negated's into *negated_low,
// in one reduction: the halves of each folded into one vector, whose two
// halves then reduce side by side.
HWY_INLINE void TwoMinima(hn::Vec<DW> lo, hn::Vec<DW> negated, float* low, float* negated_low) {
#if HWY_TARGET == HWY_SCALAR
  *low = hn::GetLane(lo);
  *negated_low = hn::GetLane(negated);
#else
  const DW dw;
  constexpr std::size_t kLanes = hn::MaxLanes(DW());
  auto both = hn::Min(hn::ConcatLowerLower(dw, negated, lo), hn::ConcatUpperUpper(dw, negated, lo));
  both = RunExtreme<kLanes / 2, true>(both);
  alignas(64) float lanes[kLanes];
  hn::Store(both, dw, lanes);
  *low = lanes[0];
  *negated_low = lanes[kLanes / 2];
#endif
}

template <bool kReversed, std::size_t kSamples, FrontCoverage kCoverage>
HWY_NOINLINE int FrontBlockImpl(const FrontBlock& b, FrontPixel* out) {
  const DW dw;
  const DWI dwi;
  const DD dd;
  const DF df;
  constexpr std::size_t kLanes = hn::MaxLanes(DW());
  constexpr std::size_t kHalf = kLanes / kHalves;  // double lanes per float vector
  static_assert(kLanes <= kMaxFloatLanes && kHalf == hn::MaxLanes(DD()), "lane layout");
  constexpr std::size_t kPixels = kSamples != 0 && kSamples < kLanes ? kLanes / kSamples : 1;
  // Lanes past the box's last pixel or the pattern's count: masked.
  constexpr bool kRagged = kPixels > 1 || kSamples == 0;
  constexpr std::size_t kGroupLanes = kPixels > 1 ? kLanes : (kSamples + kLanes - 1) / kLanes * kLanes;
  constexpr std::size_t kGroups = (kFrontBlockPixels + kPixels - 1) / kPixels;  // per row at most
  const RasterTriangle& t = *b.triangle;
  const MaskTable& table = *b.table;
  const SampleOffsets& offsets = *b.offsets;
  const DepthPlane& plane = t.depth;
  const std::size_t samples = kSamples != 0 ? kSamples : static_cast<std::size_t>(table.samples);
  const std::size_t vectors = kPixels > 1 ? 1 : (samples + kLanes - 1) / kLanes;
  const std::size_t group_lanes = vectors * kLanes;
  const std::uint64_t keep = samples >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << samples) - 1;
  const int bits = b.subpixel_bits;
  const int groups = (b.x1 - b.x0 + static_cast<int>(kPixels)) / static_cast<int>(kPixels);
  std::int64_t row_at[3], step_x[3], step_y[3];
  for (int e = 0; e < 3; ++e) {
    row_at[e] = EvaluateEdge(t.edges[e], std::int64_t{b.x0} << bits, std::int64_t{b.y0} << bits);
    step_x[e] = -t.edges[e].dy * (std::int64_t{1} << bits);  // one pixel to the right
    step_y[e] = t.edges[e].dx * (std::int64_t{1} << bits);   // one pixel down
  }
  // The sample positions of a group's lanes relative to its first pixel
  // (pixel + offset, exact: integers plus multiples of 2^-bits).
  alignas(64) double group_x[kPixels > 1 ? kLanes : 1], group_y[kPixels > 1 ? kLanes : 1];
  const double* lane_x = offsets.x.data();
  const double* lane_y = offsets.y.data();
  std::uint64_t full_word = b.full_mask;  // kFull: the group's coverage
  if constexpr (kPixels > 1) {
    for (std::size_t j = 0; j < kLanes; ++j) {
      group_x[j] = static_cast<double>(j / kSamples) + offsets.x[j % kSamples];
      group_y[j] = offsets.y[j % kSamples];
    }
    lane_x = group_x;
    lane_y = group_y;
    for (std::size_t p = 1; p < kPixels; ++p) full_word |= b.full_mask << (p * kSamples);
  }
  const auto x0 = hn::Set(dd, plane.x0), ddx = hn::Set(dd, plane.ddx), d0 = hn::Set(dd, plane.d0);
  const auto y0 = hn::Set(dd, plane.y0), ddy = hn::Set(dd, plane.ddy);
  const auto fzero = hn::Zero(dw), fone = hn::Set(dw, 1.0f);
  // LaneDepths' (x - x0)·ddx of every group of a row, for a fixed pattern.
  alignas(64) double gx[kSamples != 0 ? kGroups * kGroupLanes : 1];
  const auto x_term = [&](int px, std::size_t k) {
    const auto x = hn::Add(hn::Set(dd, static_cast<double>(px)), hn::Load(dd, lane_x + k));
    return hn::Mul(hn::Sub(x, x0), ddx);
  };
  if constexpr (kSamples != 0) {
    for (int g = 0; g < groups; ++g) {
      for (std::size_t k = 0; k < kGroupLanes; k += kHalf) {
        hn::Store(x_term(b.x0 + g * static_cast<int>(kPixels), k), dd, gx + g * kGroupLanes + k);
      }
    }
  }
  const auto minus_one = hn::Set(dwi, -1);  // x >= 0 as x > -1
  const auto inf = hn::Set(dw, HUGE_VALF), minus_inf = hn::Set(dw, -HUGE_VALF);
  alignas(64) double gy[kSamples != 0 ? kGroupLanes : kMaxFragmentSamples];
  alignas(64) float lo_lanes[kLanes], hi_lanes[kLanes];
  // One pixel a vector: the lanes of nearest and farthest of each pixel
  // kept, reduced once the box is done (about half the box's pixels).
  constexpr std::size_t kKept = kPixels == 1 ? kFrontBlockPixels * kLanes : 1;
  alignas(64) float kept_lo[kKept], kept_hi[kKept];
  FrontPixel spare;  // where the lanes past the box's last pixel go
  int n = 0;
  for (int py = b.y0; py <= b.y1; ++py) {
    const auto vy = hn::Set(dd, static_cast<double>(py));
    for (std::size_t k = 0; k < group_lanes; k += kHalf) {
      hn::Store(hn::Mul(hn::Sub(hn::Add(vy, hn::Load(dd, lane_y + k)), y0), ddy), dd, gy + k);
    }
    // The edge values at the group's first pixel: exact int64, or modulo
    // 2^32 for the int32 lanes (exact there by FrontBlockFitsInt32).
    std::int64_t at[3] = {row_at[0], row_at[1], row_at[2]};
    std::uint32_t at32[3];
    for (int e = 0; e < 3; ++e) at32[e] = static_cast<std::uint32_t>(row_at[e]);
    const float* opaque = b.opaque + static_cast<std::size_t>(py - b.y0) * b.opaque_row_stride;
    for (int g = 0; g < groups; ++g, opaque += kPixels * samples) {
      const int px = b.x0 + g * static_cast<int>(kPixels);
      const int live = kPixels > 1 ? std::min(static_cast<int>(kPixels), b.x1 - px + 1) : 1;
      std::uint64_t word = full_word;
      if constexpr (kCoverage == FrontCoverage::kInt64) {
        word = 0;
        for (std::size_t p = 0; p < kPixels; ++p) {
          word |= (EdgeMask(table, samples, at) & keep) << (p * samples);
          for (int e = 0; e < 3; ++e) at[e] += step_x[e];
        }
      }
      std::uint64_t covered_bits = 0, front = 0, undecided = 0;
      auto lo = inf, hi = kPixels > 1 ? minus_inf : inf;
      for (std::size_t v = 0; v < vectors; ++v) {
        const std::size_t k = v * kLanes;
        hn::Mask<DW> covered;
        if constexpr (kCoverage == FrontCoverage::kInt32) {
          const auto e0 = hn::Add(hn::Set(dwi, static_cast<std::int32_t>(at32[0])),
                                  hn::Load(dwi, table.lanes32[0].data() + k));
          const auto e1 = hn::Add(hn::Set(dwi, static_cast<std::int32_t>(at32[1])),
                                  hn::Load(dwi, table.lanes32[1].data() + k));
          const auto e2 = hn::Add(hn::Set(dwi, static_cast<std::int32_t>(at32[2])),
                                  hn::Load(dwi, table.lanes32[2].data() + k));
          // All three >= 0 exactly when their bitwise or is.
          covered = hn::RebindMask(dw, hn::Gt(hn::Or(hn::Or(e0, e1), e2), minus_one));
        } else {
          covered = WordMask(word >> k);
        }
        const std::size_t live_lanes = kPixels > 1 ? live * kSamples : samples - k;
        const auto in_box = hn::FirstN(dw, live_lanes);
        if constexpr (kRagged) covered = hn::And(covered, in_box);
        // LaneDepths' operations in its order, with the row's y term and,
        // for a fixed pattern, the column's x term.
        hn::Vec<DF> half[kHalves];
        for (std::size_t h = 0; h < kHalves; ++h) {
          const std::size_t lane = k + h * kHalf;
          const auto gx_h = kSamples != 0 ? hn::Load(dd, gx + g * kGroupLanes + lane)
                                          : x_term(px, lane);
          half[h] = hn::DemoteTo(df, hn::Add(d0, hn::Add(gx_h, hn::Load(dd, gy + lane))));
        }
        // The clamp to [0, 1] after the demotion, on half as many vectors:
        // demotion is monotone and keeps 0, 1 and NaN, so every lane equals
        // the clamped and demoted depth, except that a depth in (-2^-150, 0)
        // gives -0 where SampleDepth gives +0 (equal in every comparison;
        // a zero nearest or farthest the caller redoes).
        auto depth = JoinHalves(half);
        depth = hn::IfThenElse(hn::Lt(depth, fzero), fzero,
                               hn::IfThenElse(hn::Lt(fone, depth), fone, depth));
        // Lanes past the box read other pixels or the padding (masked).
        const auto o = hn::LoadU(dw, opaque + k);
        const auto closer = hn::And(covered, kReversed ? hn::Gt(depth, o) : hn::Lt(depth, o));
        const auto farther = kReversed ? hn::Gt(o, depth) : hn::Lt(o, depth);
        covered_bits |= MaskWord(covered) << k;
        front |= MaskWord(closer) << k;
        undecided |= MaskWord(hn::AndNot(hn::Or(closer, farther), covered)) << k;
        // Lanes not in front hold infinities, which never win over a front
        // lane (depths are clamped to [0, 1], and a NaN is never in front).
        if constexpr (kPixels > 1) {
          lo = hn::IfThenElse(closer, depth, inf);
          hi = hn::IfThenElse(closer, depth, minus_inf);
        } else {  // the farthest as the nearest of the negated depths
          const auto lo_v = hn::IfThenElse(closer, depth, inf);
          const auto hi_v = hn::IfThenElse(closer, hn::Neg(depth), inf);
          lo = v == 0 ? lo_v : hn::Min(lo, lo_v);
          hi = v == 0 ? hi_v : hn::Min(hi, hi_v);
        }
      }
      for (int e = 0; e < 3; ++e) {
        at32[e] += static_cast<std::uint32_t>(step_x[e] * static_cast<std::int64_t>(kPixels));
      }
      // Which of two equal values a lane reduction keeps may differ from
      // the scalar fold only for +0 and -0, which the caller redoes.
      if constexpr (kPixels > 1) {
        hn::Store(RunExtreme<kSamples, true>(lo), dw, lo_lanes);
        hn::Store(RunExtreme<kSamples, false>(hi), dw, hi_lanes);
      } else {  // reduced after the loop, for the pixels kept only
        hn::Store(lo, dw, kept_lo + n * kLanes);
        hn::Store(hi, dw, kept_hi + n * kLanes);
      }
      for (std::size_t p = 0; p < kPixels; ++p) {
        const std::size_t shift = p * samples;
        const std::uint64_t run = kPixels > 1 ? (std::uint64_t{1} << kSamples) - 1 : keep;
        FrontPixel& pixel = static_cast<int>(p) < live ? out[n] : spare;
        pixel.px = px + static_cast<int>(p);
        pixel.py = py;
        pixel.mask = (covered_bits >> shift) & run;
        pixel.front.front = (front >> shift) & run;
        pixel.front.undecided = (undecided >> shift) & run;
        if constexpr (kPixels > 1) {
          pixel.front.nearest = kReversed ? hi_lanes[shift] : lo_lanes[shift];
          pixel.front.farthest = kReversed ? lo_lanes[shift] : hi_lanes[shift];
        }
        n += pixel.mask != 0 ? 1 : 0;
      }
    }
    for (int e = 0; e < 3; ++e) row_at[e] += step_y[e];
  }
  if constexpr (kPixels == 1) {
    for (int k = 0; k < n; ++k) {
      float low, negated_high;
      TwoMinima(hn::Load(dw, kept_lo + k * kLanes), hn::Load(dw, kept_hi + k * kLanes), &low,
                &negated_high);
      out[k].front.nearest = kReversed ? -negated_high : low;
      out[k].front.farthest = kReversed ? low : -negated_high;
    }
  }
  return n;
}

template <bool kReversed, std::size_t kSamples>
HWY_INLINE int FrontBlockOfSamples(const FrontBlock& b, FrontPixel* out) {
  if (b.full) return FrontBlockImpl<kReversed, kSamples, FrontCoverage::kFull>(b, out);
  if (FrontBlockFitsInt32(b)) {
    return FrontBlockImpl<kReversed, kSamples, FrontCoverage::kInt32>(b, out);
  }
  return FrontBlockImpl<kReversed, kSamples, FrontCoverage::kInt64>(b, out);
}

template <bool kReversed>
HWY_INLINE int FrontBlockOfOrder(const FrontBlock& b, FrontPixel* out) {
  switch (b.table->samples) {
    case 4:
      return FrontBlockOfSamples<kReversed, 4>(b, out);
    case 8:
      return FrontBlockOfSamples<kReversed, 8>(b, out);
    case 16:
      return FrontBlockOfSamples<kReversed, 16>(b, out);
    default:
      return FrontBlockOfSamples<kReversed, 0>(b, out);
  }
}

int FrontBlockSimd(const FrontBlock& b, FrontPixel* out) {
  return b.reversed ? FrontBlockOfOrder<true>(b, out) : FrontBlockOfOrder<false>(b, out);
}

// FrontBaryFn: the edge values of each pixel's lowest front sample in
// scalar int64 (exact; packed branch-free, a pixel without front samples is
// written and not counted), then PerspectiveBary's double operations in its
// order over one fragment per lane: on a block of pixel-sized fragments the
// two divisions per fragment cost more than anything else here, and a lane
// division costs about what a scalar one does.
void FrontBarySimd(const FrontBary& b, FrontPixel* pixels, int n) {
  const DI di;
  const DD dd;
  const DF df;
  const std::size_t lanes = hn::Lanes(dd);
  const RasterTriangle& t = *b.triangle;
  const std::array<Edge, 3> edges = t.edges;
  const int bits = b.subpixel_bits;
  alignas(64) std::int64_t e[3][kFrontBlockPixels];
  int slot[kFrontBlockPixels];
  std::size_t count = 0;
  for (int k = 0; k < n; ++k) {
    const FrontPixel& p = pixels[k];
    const int s = std::countr_zero(p.front.front) & 63;  // 64 (none): any sample
    const std::int64_t x = SampleToFixed(p.px, b.sample_x[s], bits);
    const std::int64_t y = SampleToFixed(p.py, b.sample_y[s], bits);
    for (int j = 0; j < 3; ++j) e[j][count] = EvaluateEdge(edges[j], x, y);
    slot[count] = k;
    count += p.front.front != 0 ? 1 : 0;
  }
  if (count == 0) return;
  // The last lane group's unused lanes: 0 / 0, never stored.
  // kFrontBlockPixels is a multiple of every lane count.
  for (std::size_t k = count; k % lanes != 0; ++k) e[0][k] = e[1][k] = e[2][k] = 0;
  const auto w0 = hn::Set(dd, t.inv_w[0]), w1 = hn::Set(dd, t.inv_w[1]);
  const auto w2 = hn::Set(dd, t.inv_w[2]);
  const auto y0 = hn::Set(dd, t.bary[0].y), y1 = hn::Set(dd, t.bary[1].y);
  const auto y2 = hn::Set(dd, t.bary[2].y);
  const auto z0 = hn::Set(dd, t.bary[0].z), z1 = hn::Set(dd, t.bary[1].z);
  const auto z2 = hn::Set(dd, t.bary[2].z);
  alignas(64) float b1[kFrontBlockPixels], b2[kFrontBlockPixels];
  for (std::size_t k = 0; k < count; k += lanes) {
    const auto q0 = hn::Mul(hn::ConvertTo(dd, hn::Load(di, e[0] + k)), w0);
    const auto q1 = hn::Mul(hn::ConvertTo(dd, hn::Load(di, e[1] + k)), w1);
    const auto q2 = hn::Mul(hn::ConvertTo(dd, hn::Load(di, e[2] + k)), w2);
    const auto den = hn::Add(hn::Add(q0, q1), q2);
    const auto n1 = hn::Add(hn::Add(hn::Mul(q0, y0), hn::Mul(q1, y1)), hn::Mul(q2, y2));
    const auto n2 = hn::Add(hn::Add(hn::Mul(q0, z0), hn::Mul(q1, z1)), hn::Mul(q2, z2));
    hn::Store(hn::DemoteTo(df, hn::Div(n1, den)), df, b1 + k);
    hn::Store(hn::DemoteTo(df, hn::Div(n2, den)), df, b2 + k);
  }
  for (std::size_t k = 0; k < count; ++k) {
    FrontPixel& p = pixels[slot[k]];
    p.b1 = b1[k];
    p.b2 = b2[k];
  }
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
HWY_EXPORT(FrontBlockSimd);
HWY_EXPORT(OpaqueRectSimd);
HWY_EXPORT(FrontBarySimd);

MaskKernel ChooseMaskKernel(std::int64_t target, const std::string& where) {
  const std::size_t index = TableIndex(target);
  if (HWY_DISPATCH_TABLE(CoverageMaskRowSimd)[index] == nullptr ||
      HWY_DISPATCH_TABLE(MaskCompiledTarget)[index]() != target) {
    Fail(where, std::string("the coverage-mask kernel has no code for SIMD target ") +
                    hwy::TargetName(target));
  }
  return MaskKernel{HWY_DISPATCH_TABLE(CoverageMaskRowSimd)[index], hwy::TargetName(target)};
}

DepthKernel ChooseDepthKernel(std::int64_t target, const std::string& where) {
  const std::size_t index = TableIndex(target);
  if (HWY_DISPATCH_TABLE(DepthTestSimd)[index] == nullptr ||
      HWY_DISPATCH_TABLE(MaskCompiledTarget)[index]() != target) {
    Fail(where, std::string("the A-buffer depth kernel has no code for SIMD target ") +
                    hwy::TargetName(target));
  }
  return DepthKernel{HWY_DISPATCH_TABLE(DepthTestSimd)[index],
                     HWY_DISPATCH_TABLE(DepthsSimd)[index],
                     HWY_DISPATCH_TABLE(FrontSamplesSimd)[index],
                     HWY_DISPATCH_TABLE(FrontBlockSimd)[index],
                     HWY_DISPATCH_TABLE(OpaqueRectSimd)[index],
                     HWY_DISPATCH_TABLE(FrontBarySimd)[index]};
}

void FillSampleOffsets(const SampleContext& context, SampleOffsets& offsets) {
  const double unit = std::ldexp(1.0, -context.subpixel_bits);
  offsets.samples = static_cast<int>(context.sample_x->size());
  offsets.x.fill(0.0);
  offsets.y.fill(0.0);
  for (int s = 0; s < offsets.samples; ++s) {
    offsets.x[s] = static_cast<double>((*context.sample_x)[s]) * unit;
    offsets.y[s] = static_cast<double>((*context.sample_y)[s]) * unit;
  }
}

void FillMaskTable(const RasterTriangle& t, const SampleContext& context, MaskTable& table) {
  const int samples = static_cast<int>(context.sample_x->size());
  table.samples = samples;
  // lanes32 as far as the widest vector of int32 lanes (16) reads it.
  const int lanes = std::min(std::max(samples, 16), kMaxFragmentSamples);
  for (int e = 0; e < 3; ++e) {
    const Edge& edge = t.edges[e];
    std::int64_t reach = 0;
    for (int s = 0; s < samples; ++s) {
      const std::int64_t offset =
          edge.dx * (*context.sample_y)[s] - edge.dy * (*context.sample_x)[s] + edge.bias;
      table.offset[e][s] = offset;
      reach = std::max(reach, offset < 0 ? -offset : offset);
    }
    table.reach[e] = reach;
    // Below 2^49 + 15·2^47 in magnitude (MaskTable): no int64 overflow;
    // the conversion to int32 is modulo 2^32 (C++20).
    const std::int64_t step = -edge.dy * (std::int64_t{1} << context.subpixel_bits);
    std::int64_t pixel = 0;
    for (int j = 0, s = 0; j < lanes; ++j) {
      table.lanes32[e][j] = static_cast<std::int32_t>(table.offset[e][s] + pixel);
      if (++s == samples) {
        s = 0;
        pixel += step;
      }
    }
  }
}

// The biased value of edge e at sample s of pixel (px, py) is E(px, py) +
// offset[e][s], E the edge at the pixel's origin. E is affine in (px, py),
// so over the box it lies between its values at the four corner pixels, and
// |E + offset| <= max |E(corner)| + reach[e]. When that is at most
// 2^31 - 1 the kernel's int32 lanes, which hold E modulo 2^32 plus lanes32
// (the conversions and the lanes' adds are all modulo 2^32), hold the value
// itself, and its sign is exact. Lanes of pixels past the box may wrap:
// the kernel masks them.
bool FrontBlockFitsInt32(const FrontBlock& block) {
  constexpr std::int64_t kMax = std::numeric_limits<std::int32_t>::max();
  const int bits = block.subpixel_bits;
  for (int e = 0; e < 3; ++e) {
    const std::int64_t room = kMax - block.table->reach[e];
    if (room < 0) return false;
    const Edge& edge = block.triangle->edges[e];
    for (const int py : {block.y0, block.y1}) {
      for (const int px : {block.x0, block.x1}) {
        const std::int64_t at =
            EvaluateEdge(edge, std::int64_t{px} << bits, std::int64_t{py} << bits);
        if (at > room || at < -room) return false;
      }
    }
  }
  return true;
}

}  // namespace tessera::raster::detail
#endif  // HWY_ONCE
