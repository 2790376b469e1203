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

struct TileKernel {
  void (*run)(const TileInput& input, TileCounts& counts) = nullptr;
  std::string name;         ///< hwy::TargetName of the target, e.g. "AVX2"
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

/// The Highway target bit of an isa name ("scalar" is EMU128), 0 for a name
/// that is none of scalar, sse4, avx2, avx512.
inline std::int64_t TargetOfName(const std::string& isa) {
  if (isa == "scalar") return HWY_EMU128;
  if (isa == "sse4") return HWY_SSE4;
  if (isa == "avx2") return HWY_AVX2;
  if (isa == "avx512") return HWY_AVX3;
  return 0;
}

/// Highway targets this CPU and build can run, widest first.
std::vector<std::int64_t> AvailableTargets();

/// The kernel for isa "auto" (widest available), "scalar" (EMU128), "sse4",
/// "avx2" or "avx512" (AVX3); throws Error naming `where` for an unknown name
/// or a target this CPU or build cannot run.
TileKernel ChooseTileKernel(const std::string& isa, const std::string& where);

}  // namespace tessera::raster::detail
