// The fused transparent kernel of the A-buffer's fast tile path
// (detail/abuffer.h FrontBlockFn), written once against Highway and compiled
// for every x86 target: a transparent triangle's coverage, per-sample depths
// and front test against the opaque surface over a block of pixels, bit for
// bit FrontBlockReference's (abuffer_reference.cpp) on every target.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "raster/abuffer_front_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>

#include "raster/detail/abuffer.h"
#include "raster/detail/abuffer_lanes-inl.h"
#include "raster/detail/fixed.h"
#include "raster/detail/simd.h"

HWY_BEFORE_NAMESPACE();
namespace tessera::raster::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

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
using DWU = hn::RebindToUnsigned<DW>;

enum class FrontCoverage { kFull, kInt32, kInt64 };

// The widest vector of int32 lanes this file is written for (AVX-512):
// SampleOffsets' lane tables hold that many lanes at least.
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
  constexpr std::size_t kGroupLanes =
      kPixels > 1 ? kLanes : (kSamples + kLanes - 1) / kLanes * kLanes;
  constexpr std::size_t kGroups = (kFrontBlockPixels + kPixels - 1) / kPixels;  // per row at most
  const RasterTriangle& t = *b.triangle;
  const SampleOffsets& offsets = *b.offsets;
  const DepthPlane& plane = t.depth;
  const std::size_t samples = kSamples != 0 ? kSamples : static_cast<std::size_t>(offsets.samples);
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
  // The int32 lanes' offsets from the group's first pixel origin:
  // dx·oy − dy·ox + bias + pixel·step_x of each lane's sample and pixel,
  // modulo 2^32 (unsigned lanes wrap).
  alignas(64) std::uint32_t lanes32[3][kSamples != 0 ? kGroupLanes : kMaxFragmentSamples];
  if constexpr (kCoverage == FrontCoverage::kInt32) {
    const DWU dwu;
    for (int e = 0; e < 3; ++e) {
      const Edge& edge = t.edges[e];
      const auto dx = hn::Set(dwu, static_cast<std::uint32_t>(edge.dx));
      const auto dy = hn::Set(dwu, static_cast<std::uint32_t>(edge.dy));
      const auto bias = hn::Set(dwu, static_cast<std::uint32_t>(edge.bias));
      const auto step = hn::Set(dwu, static_cast<std::uint32_t>(step_x[e]));
      for (std::size_t k = 0; k < group_lanes; k += kLanes) {
        const auto ox = hn::BitCast(dwu, hn::Load(dwi, offsets.lane_x.data() + k));
        const auto oy = hn::BitCast(dwu, hn::Load(dwi, offsets.lane_y.data() + k));
        const auto pixel = hn::BitCast(dwu, hn::Load(dwi, offsets.lane_pixel.data() + k));
        const auto offset = hn::Add(hn::Sub(hn::Mul(dx, oy), hn::Mul(dy, ox)), bias);
        hn::Store(hn::Add(offset, hn::Mul(step, pixel)), dwu, lanes32[e] + k);
      }
    }
  }
  // EdgeMask's table, for the int64 lanes only (exact int64, as FillMaskTable).
  std::conditional_t<kCoverage == FrontCoverage::kInt64, MaskTable, char> table{};
  if constexpr (kCoverage == FrontCoverage::kInt64) {
    table.samples = static_cast<int>(samples);
    for (int e = 0; e < 3; ++e) {
      const Edge& edge = t.edges[e];
      for (std::size_t s = 0; s < samples; ++s) {
        table.offset[e][s] =
            edge.dx * offsets.lane_y[s] - edge.dy * offsets.lane_x[s] + edge.bias;
      }
    }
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
          const DWU dwu;
          const auto e0 = hn::Add(hn::Set(dwu, at32[0]), hn::Load(dwu, lanes32[0] + k));
          const auto e1 = hn::Add(hn::Set(dwu, at32[1]), hn::Load(dwu, lanes32[1] + k));
          const auto e2 = hn::Add(hn::Set(dwu, at32[2]), hn::Load(dwu, lanes32[2] + k));
          // All three >= 0 exactly when their bitwise or is.
          const auto any = hn::BitCast(dwi, hn::Or(hn::Or(e0, e1), e2));
          covered = hn::RebindMask(dw, hn::Gt(any, minus_one));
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
  switch (b.offsets->samples) {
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

std::int64_t FrontCompiledTarget() { return HWY_TARGET; }

}  // namespace HWY_NAMESPACE
}  // namespace tessera::raster::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace tessera::raster::detail {

HWY_EXPORT(FrontBlockSimd);
HWY_EXPORT(FrontCompiledTarget);

FrontBlockFn ChooseFrontBlockKernel(std::int64_t target, const std::string& where) {
  const std::size_t index = TableIndex(target);
  if (HWY_DISPATCH_TABLE(FrontBlockSimd)[index] == nullptr ||
      HWY_DISPATCH_TABLE(FrontCompiledTarget)[index]() != target) {
    Fail(where, std::string("the fused transparent kernel has no code for SIMD target ") +
                    hwy::TargetName(target));
  }
  return HWY_DISPATCH_TABLE(FrontBlockSimd)[index];
}

// The biased value of edge e at sample s of pixel (px, py) is E(px, py) +
// offset_s, E the edge at the pixel's origin and offset_s = dx·oy_s −
// dy·ox_s + bias, at most reach = |dx|·reach_y + |dy|·reach_x + |bias| in
// magnitude (below 2^48: |dx|, |dy| < 2^31 and the offsets below 2^16). E
// is affine in (px, py), so over the box it lies between its values at the
// four corner pixels, and |E + offset_s| <= max |E(corner)| + reach. When
// that is at most 2^31 - 1 the kernel's int32 lanes, which hold E modulo
// 2^32 plus offset_s modulo 2^32 (unsigned lanes and conversions, all
// modulo 2^32), hold the value itself, and its sign is exact. Lanes of
// pixels past the box may wrap: the kernel masks them.
bool FrontBlockFitsInt32(const FrontBlock& block) {
  constexpr std::int64_t kMax = std::numeric_limits<std::int32_t>::max();
  const int bits = block.subpixel_bits;
  const auto magnitude = [](std::int64_t v) { return v < 0 ? -v : v; };
  for (int e = 0; e < 3; ++e) {
    const Edge& edge = block.triangle->edges[e];
    const std::int64_t reach = magnitude(edge.dx) * block.offsets->reach_y +
                               magnitude(edge.dy) * block.offsets->reach_x + magnitude(edge.bias);
    const std::int64_t room = kMax - reach;
    if (room < 0) return false;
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
