// Lane types and the int64 coverage lanes shared by the A-buffer's Highway
// kernels (abuffer_simd.cpp, abuffer_front_simd.cpp). Included once per
// target by foreach_target.h, hence the guard that toggles with
// HWY_TARGET_TOGGLE instead of #pragma once.
#if defined(TESSERA_RASTER_DETAIL_ABUFFER_LANES_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef TESSERA_RASTER_DETAIL_ABUFFER_LANES_INL_H_
#undef TESSERA_RASTER_DETAIL_ABUFFER_LANES_INL_H_
#else
#define TESSERA_RASTER_DETAIL_ABUFFER_LANES_INL_H_
#endif

#include <hwy/highway.h>

#include <cstddef>
#include <cstdint>

#include "raster/detail/abuffer.h"

HWY_BEFORE_NAMESPACE();
namespace tessera::raster::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using DI = hn::ScalableTag<std::int64_t>;  // coverage lanes, exact for any edge value
using DD = hn::ScalableTag<double>;        // depth lanes: SampleDepth's doubles
using DF = hn::Rebind<float, DD>;          // the depths rounded, as many lanes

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

}  // namespace HWY_NAMESPACE
}  // namespace tessera::raster::detail
HWY_AFTER_NAMESPACE();

#endif  // TESSERA_RASTER_DETAIL_ABUFFER_LANES_INL_H_
