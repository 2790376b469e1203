// Choice of the SIMD tile kernel: the Highway target that runs the tiled
// engine's tile stage, forced by RenderOptions::isa or the best the CPU has.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <hwy/targets.h>

#include "raster/detail/tiled.h"

namespace tessera::raster::detail {

/// One renderer's ISA choice: the tile kernel of that target, its Highway
/// target bit (which setup, the vertex stage and the A-buffer kernels index
/// their dispatch tables with, TableIndex) and its name.
struct TileKernel {
  void (*run)(const TileInput& input, TileCounts& counts) = nullptr;
  Isa isa = Isa::kScalar;   ///< never kAuto: the one chosen
  std::string name;         ///< ToString(isa), as stats report it
  std::int64_t target = 0;  ///< Highway target bit
  /// The frame's lane tables (MakeTileTables), built before the first tile
  /// runs; shared read-only by every tile task.
  std::shared_ptr<const TileTables> tables;
};

/// The slot of a Highway dispatch table (HWY_DISPATCH_TABLE) that holds the
/// code of a target bit: slot 0 is Highway's initializer, the dynamic
/// targets follow in bit order, EMU128/SCALAR last. Every SIMD module of the
/// raster (tile, vertex, A-buffer kernels) indexes its tables with this.
inline std::size_t TableIndex(std::int64_t target) {
  if (target == HWY_EMU128 || target == HWY_SCALAR) return HWY_MAX_DYNAMIC_TARGETS + 1;
  const auto shifted = static_cast<std::uint64_t>(HWY_CHOSEN_TARGET_SHIFT(target));
  return static_cast<std::size_t>(hwy::Num0BitsBelowLS1Bit_Nonzero64(shifted));
}

/// The Highway target bit of an ISA (kScalar is EMU128; kAuto has none: 0).
inline std::int64_t TargetOfIsa(Isa isa) {
  switch (isa) {
    case Isa::kScalar:
      return HWY_EMU128;
    case Isa::kSse4:
      return HWY_SSE4;
    case Isa::kAvx2:
      return HWY_AVX2;
    case Isa::kAvx512:
      return HWY_AVX3;
    case Isa::kAuto:
      break;
  }
  return 0;
}

/// The ISA of a Highway target bit (EMU128 and SCALAR are kScalar).
inline Isa IsaOfTarget(std::int64_t target) {
  if (target == HWY_AVX3) return Isa::kAvx512;
  if (target == HWY_AVX2) return Isa::kAvx2;
  if (target == HWY_SSE4) return Isa::kSse4;
  return Isa::kScalar;
}

/// Highway targets this CPU and build can run that an Isa names, widest
/// first.
std::vector<std::int64_t> AvailableTargets();

/// The kernel for kAuto (widest available), kScalar (EMU128 or SCALAR),
/// kSse4, kAvx2 or kAvx512 (AVX3); throws Error naming `where` for a target
/// this CPU or build cannot run.
TileKernel ChooseTileKernel(Isa isa, const std::string& where);

}  // namespace tessera::raster::detail
