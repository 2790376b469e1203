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

// The kernel's lanes: full vectors of float lanes (DW) and the double
// lanes of their two halves.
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
#if HWY_TARGET <= HWY_AVX3
  hn::Mask<DW> m;
  m.raw = static_cast<decltype(m.raw)>(word);
  return m;
#else
  std::uint8_t packed[8];
  for (std::size_t i = 0; i < 8; ++i) packed[i] = static_cast<std::uint8_t>(word >> (8 * i));
  return hn::LoadMaskBits(DW(), packed);
#endif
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

// What FrontBlockImpl's passes share, made once per call: the lane layout,
// the edge values at the box's first pixel and their steps, the coverage
// tables of the coverage kind, and the plane's x term per column and y term
// per row (fixed patterns).
template <std::size_t kSamples, FrontCoverage kCoverage>
struct FrontTables {
  static constexpr std::size_t kLanes = hn::MaxLanes(DW());
  static constexpr std::size_t kHalf = kLanes / kHalves;  // double lanes per float vector
  static_assert(kLanes <= kMaxFloatLanes && kHalf == hn::MaxLanes(DD()), "lane layout");
  static constexpr std::size_t kPixels = kSamples != 0 && kSamples < kLanes ? kLanes / kSamples : 1;
  static constexpr std::size_t kGroupLanes =
      kPixels > 1 ? kLanes : (kSamples + kLanes - 1) / kLanes * kLanes;
  static constexpr std::size_t kGroups = (kFrontBlockPixels + kPixels - 1) / kPixels;  // per row
  // The lanes of one group: a fixed pattern's, or the widest pattern's.
  static constexpr std::size_t kTableLanes = kSamples != 0 ? kGroupLanes : kMaxFragmentSamples;

  // The pattern's samples, vectors per group, lanes per group and bits of
  // one pixel: constants for a fixed pattern, read from these otherwise.
  static constexpr std::size_t kVectors = kPixels > 1 ? 1 : kGroupLanes / kLanes;
  std::size_t pattern_samples = 0, pattern_vectors = 0;
  std::size_t Samples() const { return kSamples != 0 ? kSamples : pattern_samples; }
  std::size_t Vectors() const { return kSamples != 0 ? kVectors : pattern_vectors; }
  std::size_t GroupLanes() const { return Vectors() * kLanes; }
  std::uint64_t Keep() const {
    return Samples() >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << Samples()) - 1;
  }
  std::uint64_t full_word = 0;  // kFull: a group's coverage
  int groups = 0;               // per row
  std::int64_t row_at[3], step_x[3], step_y[3];
  // The int32 lanes' offsets from the group's first pixel origin:
  // dx·oy − dy·ox + bias + pixel·step_x of each lane's sample and pixel,
  // modulo 2^32 (unsigned lanes wrap).
  alignas(64) std::uint32_t lanes32[3][kTableLanes];
  // EdgeMask's table, for the int64 lanes only (exact int64, as FillMaskTable).
  std::conditional_t<kCoverage == FrontCoverage::kInt64, MaskTable, char> table{};
  // The sample positions of a group's lanes relative to its first pixel
  // (pixel + offset, exact: integers plus multiples of 2^-bits).
  alignas(64) double group_x[kPixels > 1 ? kLanes : 1], group_y[kPixels > 1 ? kLanes : 1];
  const double* lane_x = nullptr;
  const double* lane_y = nullptr;
  // LaneDepths' (x - x0)·ddx of every group of a row and (y - y0)·ddy of
  // every row, for a fixed pattern.
  alignas(64) double gx[kSamples != 0 ? kGroups * kGroupLanes : 1];
  alignas(64) double gy[kSamples != 0 ? kFrontBlockPixels * kGroupLanes : 1];
};

template <std::size_t kSamples, FrontCoverage kCoverage>
HWY_INLINE void FillFrontTables(const FrontBlock& b, FrontTables<kSamples, kCoverage>& f) {
  using Tables = FrontTables<kSamples, kCoverage>;
  constexpr std::size_t kLanes = Tables::kLanes, kHalf = Tables::kHalf;
  constexpr std::size_t kPixels = Tables::kPixels, kGroupLanes = Tables::kGroupLanes;
  const DD dd;
  const RasterTriangle& t = *b.triangle;
  const SampleOffsets& offsets = *b.offsets;
  const DepthPlane& plane = t.depth;
  f.pattern_samples = static_cast<std::size_t>(offsets.samples);
  f.pattern_vectors = kPixels > 1 ? 1 : (f.pattern_samples + kLanes - 1) / kLanes;
  f.groups = (b.x1 - b.x0 + static_cast<int>(kPixels)) / static_cast<int>(kPixels);
  const int bits = b.subpixel_bits;
  for (int e = 0; e < 3; ++e) {
    f.row_at[e] = EvaluateEdge(t.edges[e], std::int64_t{b.x0} << bits, std::int64_t{b.y0} << bits);
    f.step_x[e] = -t.edges[e].dy * (std::int64_t{1} << bits);  // one pixel to the right
    f.step_y[e] = t.edges[e].dx * (std::int64_t{1} << bits);   // one pixel down
  }
  if constexpr (kCoverage == FrontCoverage::kInt32) {
    const DWI dwi;
    const DWU dwu;
    for (int e = 0; e < 3; ++e) {
      const Edge& edge = t.edges[e];
      const auto dx = hn::Set(dwu, static_cast<std::uint32_t>(edge.dx));
      const auto dy = hn::Set(dwu, static_cast<std::uint32_t>(edge.dy));
      const auto bias = hn::Set(dwu, static_cast<std::uint32_t>(edge.bias));
      const auto step = hn::Set(dwu, static_cast<std::uint32_t>(f.step_x[e]));
      for (std::size_t k = 0; k < f.GroupLanes(); k += kLanes) {
        const auto ox = hn::BitCast(dwu, hn::Load(dwi, offsets.lane_x.data() + k));
        const auto oy = hn::BitCast(dwu, hn::Load(dwi, offsets.lane_y.data() + k));
        const auto pixel = hn::BitCast(dwu, hn::Load(dwi, offsets.lane_pixel.data() + k));
        const auto offset = hn::Add(hn::Sub(hn::Mul(dx, oy), hn::Mul(dy, ox)), bias);
        hn::Store(hn::Add(offset, hn::Mul(step, pixel)), dwu, f.lanes32[e] + k);
      }
    }
  }
  if constexpr (kCoverage == FrontCoverage::kInt64) {
    f.table.samples = static_cast<int>(f.Samples());
    for (int e = 0; e < 3; ++e) {
      const Edge& edge = t.edges[e];
      for (std::size_t s = 0; s < f.Samples(); ++s) {
        f.table.offset[e][s] =
            edge.dx * offsets.lane_y[s] - edge.dy * offsets.lane_x[s] + edge.bias;
      }
    }
  }
  f.lane_x = offsets.x.data();
  f.lane_y = offsets.y.data();
  f.full_word = b.full_mask;
  if constexpr (kPixels > 1) {
    for (std::size_t j = 0; j < kLanes; ++j) {
      f.group_x[j] = static_cast<double>(j / kSamples) + offsets.x[j % kSamples];
      f.group_y[j] = offsets.y[j % kSamples];
    }
    f.lane_x = f.group_x;
    f.lane_y = f.group_y;
    for (std::size_t p = 1; p < kPixels; ++p) f.full_word |= b.full_mask << (p * kSamples);
  }
  if constexpr (kSamples != 0) {
    const auto x0 = hn::Set(dd, plane.x0), ddx = hn::Set(dd, plane.ddx);
    const auto y0 = hn::Set(dd, plane.y0), ddy = hn::Set(dd, plane.ddy);
    for (int g = 0; g < f.groups; ++g) {
      const auto vx = hn::Set(dd, static_cast<double>(b.x0 + g * static_cast<int>(kPixels)));
      for (std::size_t k = 0; k < kGroupLanes; k += kHalf) {
        const auto x = hn::Add(vx, hn::Load(dd, f.lane_x + k));
        hn::Store(hn::Mul(hn::Sub(x, x0), ddx), dd, f.gx + g * kGroupLanes + k);
      }
    }
    for (int py = b.y0; py <= b.y1; ++py) {
      const auto vy = hn::Set(dd, static_cast<double>(py));
      double* row = f.gy + static_cast<std::size_t>(py - b.y0) * kGroupLanes;
      for (std::size_t k = 0; k < kGroupLanes; k += kHalf) {
        hn::Store(hn::Mul(hn::Sub(hn::Add(vy, hn::Load(dd, f.lane_y + k)), y0), ddy), dd, row + k);
      }
    }
  }
}

// A box's groups with at least one covered sample (FrontBlockImpl's first
// pass), row-major: group g of row `row` and its coverage word (bit j: lane
// j of the group's vectors). One more entry than a box has pixels: the pass
// writes every group and advances only past covered ones.
struct CoveredGroups {
  int count = 0;
  std::uint8_t group[kFrontBlockPixels + 1], row[kFrontBlockPixels + 1];
  std::uint64_t word[kFrontBlockPixels + 1];
};

// Pass 1: the coverage of every group of the box (int32 lanes, EdgeMask's
// int64 lanes or the full mask), lanes past the box's last pixel or the
// pattern's count cleared.
template <std::size_t kSamples, FrontCoverage kCoverage>
HWY_INLINE void CoverGroups(const FrontBlock& b, const FrontTables<kSamples, kCoverage>& f,
                            CoveredGroups& out) {
  using Tables = FrontTables<kSamples, kCoverage>;
  constexpr std::size_t kLanes = Tables::kLanes, kPixels = Tables::kPixels;
  const DW dw;
  const DWI dwi;
  const DWU dwu;
  [[maybe_unused]] const auto minus_one = hn::Set(dwi, -1);  // x >= 0 as x > -1
  // The int32 lanes' step from a group to the next, modulo 2^32: added to
  // vectors of the edge values, not broadcast per group.
  hn::Vec<DWU> step32[3];
  for (int e = 0; e < 3; ++e) {
    step32[e] = hn::Set(dwu, static_cast<std::uint32_t>(f.step_x[e] *
                                                        static_cast<std::int64_t>(kPixels)));
  }
  std::int64_t row_at[3] = {f.row_at[0], f.row_at[1], f.row_at[2]};
  int m = 0;
  for (int row = 0; row <= b.y1 - b.y0; ++row) {
    // The edge values at the group's first pixel: exact int64, or modulo
    // 2^32 for the int32 lanes (exact there by FrontBlockFitsInt32).
    std::int64_t at[3] = {row_at[0], row_at[1], row_at[2]};
    hn::Vec<DWU> at32[3];
    for (int e = 0; e < 3; ++e) at32[e] = hn::Set(dwu, static_cast<std::uint32_t>(row_at[e]));
    for (int g = 0; g < f.groups; ++g) {
      std::uint64_t word = f.full_word;
      if constexpr (kCoverage == FrontCoverage::kInt64) {
        word = 0;
        for (std::size_t p = 0; p < kPixels; ++p) {
          word |= (EdgeMask(f.table, f.Samples(), at) & f.Keep()) << (p * f.Samples());
          for (int e = 0; e < 3; ++e) at[e] += f.step_x[e];
        }
      }
      if constexpr (kCoverage == FrontCoverage::kInt32) {
        word = 0;
        for (std::size_t v = 0; v < f.Vectors(); ++v) {
          const std::size_t k = v * kLanes;
          const auto e0 = hn::Add(at32[0], hn::Load(dwu, f.lanes32[0] + k));
          const auto e1 = hn::Add(at32[1], hn::Load(dwu, f.lanes32[1] + k));
          const auto e2 = hn::Add(at32[2], hn::Load(dwu, f.lanes32[2] + k));
          // All three >= 0 exactly when their bitwise or is.
          const auto any = hn::BitCast(dwi, hn::Or(hn::Or(e0, e1), e2));
          word |= MaskWord(hn::RebindMask(dw, hn::Gt(any, minus_one))) << k;
        }
        for (int e = 0; e < 3; ++e) at32[e] = hn::Add(at32[e], step32[e]);
      }
      if constexpr (kPixels > 1) {  // the pixels in the box
        const int px = b.x0 + g * static_cast<int>(kPixels);
        const int live = std::min(static_cast<int>(kPixels), b.x1 - px + 1);
        word &= (std::uint64_t{1} << (live * kSamples)) - 1;
      } else {
        word &= f.Keep();
      }
      out.group[m] = static_cast<std::uint8_t>(g);
      out.row[m] = static_cast<std::uint8_t>(row);
      out.word[m] = word;
      m += word != 0 ? 1 : 0;
    }
    for (int e = 0; e < 3; ++e) row_at[e] += f.step_y[e];
  }
  out.count = m;
}

// The fused transparent kernel (FrontBlockFn): CoverageMaskRowSimd and
// FrontSamplesSimd over a block of pixels, the same bits and the same
// float depths, in two passes over full vectors of float lanes (DW):
//  - a pattern narrower than a vector puts kPixels pixels of a row in one
//    group (lane j: sample j % samples of the group's pixel j / samples), a
//    wider one takes `vectors` vectors per pixel (a group of one);
//  - pass 1 (CoverGroups) computes the coverage of every group of the box
//    and keeps those with a covered sample, without a branch on coverage
//    (whether a pixel of a box half covered is covered is a coin toss for a
//    predictor); coverage comes from int32 lanes (one vector per edge for
//    16 samples on AVX-512, where int64 took two) when FrontBlockFitsInt32
//    proves them exact, else from EdgeMask's int64 lanes, or is the full
//    mask;
//  - pass 2 computes depths, the front test and nearest and farthest for
//    the kept groups only (a box holds about twice the pixels its triangle
//    covers), writing a group's pixels to out[n] with n advanced by whether
//    the pixel's mask is empty;
//  - the plane's x term per column and y term per row are computed once
//    per call (fixed patterns), so a pixel's depth is two adds, the clamp
//    and the demotion: DepthPixel's operations in its order.
// Nearest and farthest are reduced over each pixel's lanes, or over each
// run of `samples` lanes of a vector of several pixels.
template <bool kReversed, std::size_t kSamples, FrontCoverage kCoverage>
HWY_NOINLINE int FrontBlockImpl(const FrontBlock& b, FrontPixel* out) {
  using Tables = FrontTables<kSamples, kCoverage>;
  constexpr std::size_t kLanes = Tables::kLanes, kHalf = Tables::kHalf;
  constexpr std::size_t kPixels = Tables::kPixels, kGroupLanes = Tables::kGroupLanes;
  const DW dw;
  const DD dd;
  const DF df;
  Tables f;
  FillFrontTables(b, f);
  CoveredGroups covered_groups;
  CoverGroups(b, f, covered_groups);
  const DepthPlane& plane = b.triangle->depth;
  const std::size_t samples = f.Samples();
  const auto x0 = hn::Set(dd, plane.x0), ddx = hn::Set(dd, plane.ddx), d0 = hn::Set(dd, plane.d0);
  const auto y0 = hn::Set(dd, plane.y0), ddy = hn::Set(dd, plane.ddy);
  const auto fzero = hn::Zero(dw), fone = hn::Set(dw, 1.0f);
  const auto inf = hn::Set(dw, HUGE_VALF), minus_inf = hn::Set(dw, -HUGE_VALF);
  [[maybe_unused]] alignas(64) float lo_lanes[kLanes], hi_lanes[kLanes];
  [[maybe_unused]] FrontPixel spare;  // where the lanes past the box's last pixel go
  int n = 0;
  for (int u = 0; u < covered_groups.count; ++u) {
    const int g = covered_groups.group[u], row = covered_groups.row[u];
    const std::uint64_t word = covered_groups.word[u];
    const int px = b.x0 + g * static_cast<int>(kPixels), py = b.y0 + row;
    const float* opaque = b.opaque + static_cast<std::size_t>(row) * b.opaque_row_stride +
                          static_cast<std::size_t>(g) * kPixels * samples;
    const double* gx = f.gx + static_cast<std::size_t>(g) * kGroupLanes;
    const double* gy = f.gy + static_cast<std::size_t>(row) * kGroupLanes;
    std::uint64_t front = 0, undecided = 0;
    auto lo = inf, hi = kPixels > 1 ? minus_inf : inf;
    for (std::size_t v = 0; v < f.Vectors(); ++v) {
      const std::size_t k = v * kLanes;
      const auto covered = WordMask(word >> k);
      // LaneDepths' operations in its order, with the row's y term and the
      // column's x term (tables for a fixed pattern).
      hn::Vec<DF> half[kHalves];
      for (std::size_t h = 0; h < kHalves; ++h) {
        const std::size_t lane = k + h * kHalf;
        hn::Vec<DD> x_term, y_term;
        if constexpr (kSamples != 0) {
          x_term = hn::Load(dd, gx + lane);
          y_term = hn::Load(dd, gy + lane);
        } else {
          const auto x =
              hn::Add(hn::Set(dd, static_cast<double>(px)), hn::Load(dd, f.lane_x + lane));
          const auto y =
              hn::Add(hn::Set(dd, static_cast<double>(py)), hn::Load(dd, f.lane_y + lane));
          x_term = hn::Mul(hn::Sub(x, x0), ddx);
          y_term = hn::Mul(hn::Sub(y, y0), ddy);
        }
        half[h] = hn::DemoteTo(df, hn::Add(d0, hn::Add(x_term, y_term)));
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
    // Which of two equal values a lane reduction keeps may differ from
    // the scalar fold only for +0 and -0, which the caller redoes.
    if constexpr (kPixels > 1) {
      hn::Store(RunExtreme<kSamples, true>(lo), dw, lo_lanes);
      hn::Store(RunExtreme<kSamples, false>(hi), dw, hi_lanes);
      const int live = std::min(static_cast<int>(kPixels), b.x1 - px + 1);
      for (std::size_t p = 0; p < kPixels; ++p) {
        const std::size_t shift = p * kSamples;
        constexpr std::uint64_t kRun = (std::uint64_t{1} << kSamples) - 1;
        FrontPixel& pixel = static_cast<int>(p) < live ? out[n] : spare;
        pixel.px = px + static_cast<int>(p);
        pixel.py = py;
        pixel.mask = (word >> shift) & kRun;
        pixel.front.front = (front >> shift) & kRun;
        pixel.front.undecided = (undecided >> shift) & kRun;
        pixel.front.nearest = kReversed ? hi_lanes[shift] : lo_lanes[shift];
        pixel.front.farthest = kReversed ? lo_lanes[shift] : hi_lanes[shift];
        n += pixel.mask != 0 ? 1 : 0;
      }
    } else {  // a covered pixel
      float low, negated_high;
      TwoMinima(lo, hi, &low, &negated_high);
      FrontPixel& pixel = out[n++];
      pixel.px = px;
      pixel.py = py;
      pixel.mask = word;
      pixel.front.front = front;
      pixel.front.undecided = undecided;
      pixel.front.nearest = kReversed ? -negated_high : low;
      pixel.front.farthest = kReversed ? low : -negated_high;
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
