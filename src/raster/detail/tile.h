// The sample loop of the reference rasterizer: one set-up triangle against
// every sample of its clamped bounding box, in a fixed order (rows, pixels,
// pattern samples), with the depth test and the visibility-buffer writes.
#pragma once

#include <cstdint>
#include <vector>

#include "core/core.h"
#include "raster/detail/setup.h"
#include "raster/raster.h"

namespace tessera::raster::detail {

/// What the sample loop writes: a visibility buffer (depth-tested) and/or
/// coverage counts (not depth-tested); either may be null.
struct SampleTargets {
  VisibilityBuffer* visibility = nullptr;
  CoverageCounts* coverage = nullptr;
};

/// Per-frame constants of the sample loop.
struct SampleContext {
  int width = 0;
  int subpixel_bits = 8;
  DepthFormat format = DepthFormat::kF32Reversed;
  const std::vector<std::int64_t>* sample_x = nullptr;  ///< pattern offsets, fixed point
  const std::vector<std::int64_t>* sample_y = nullptr;
};

/// The window depth stored for a covered sample at fixed-point (sx, sy):
/// the depth plane evaluated at the exact sample position, clamped to [0,1]
/// (clipping keeps d in [0,1] up to rounding), in the format.
float SampleDepth(const RasterTriangle& triangle, std::int64_t sx, std::int64_t sy, int bits,
                  DepthFormat format);

/// Perspective-correct barycentrics (of the original triangle) at a covered
/// sample with unbiased edge values e0, e1, e2, in a fixed operation order
/// that every kernel reproduces.
glm::dvec3 PerspectiveBary(const RasterTriangle& triangle, std::int64_t e0, std::int64_t e1,
                           std::int64_t e2);

/// Rasterizes one triangle of instance `mesh_id`; returns the number of
/// samples that passed the depth test and were written.
std::int64_t RasterizeTriangle(const RasterTriangle& triangle, std::uint32_t mesh_id,
                               const SampleContext& context, const SampleTargets& targets);

}  // namespace tessera::raster::detail
