// The sample loop of the reference rasterizer: one set-up triangle against
// every sample of its clamped bounding box, in a fixed order (rows, pixels,
// pattern samples), with the depth test and the visibility-buffer writes.
#pragma once

#include <algorithm>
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
  bool depth_test = true;  ///< false: every covered sample is written (later wins)
  Precision precision = Precision::kExact;
};

/// The window depth stored for a covered sample at fixed-point (sx, sy):
/// the depth plane evaluated at the exact sample position, clamped to [0,1]
/// (clipping keeps d in [0,1] up to rounding), in the format.
float SampleDepth(const RasterTriangle& triangle, std::int64_t sx, std::int64_t sy, int bits,
                  DepthFormat format);

/// The fast contract's stored depth at a covered sample whose unbiased edge
/// values opposite v1 and v2 are e1, e2 (DESIGN's precision contracts):
/// w_k = f32(f64(e_k)) / f32(2A), z = z0 + (w1·(z1 - z0) + w2·(z2 - z0)) in
/// fp32 with separate multiplies and adds, clamped to [0, 1], stored as
/// StoreDepth stores double(z). Triangles whose terms are not finite take
/// SampleDepth (the caller's choice: `fast.finite`).
inline float FastSampleDepth(const FastDepth& f, std::int64_t e1, std::int64_t e2,
                             DepthFormat format) {
  const float w1 = static_cast<float>(static_cast<double>(e1)) / f.twice_area;
  const float w2 = static_cast<float>(static_cast<double>(e2)) / f.twice_area;
  const float z = std::clamp(f.z0 + (w1 * f.dz1 + w2 * f.dz2), 0.0f, 1.0f);
  return StoreDepth(format, static_cast<double>(z));
}

/// The stored depth of a covered sample by `context`'s contract.
inline float ContractDepth(const RasterTriangle& t, std::int64_t sx, std::int64_t sy,
                           std::int64_t e1, std::int64_t e2, const SampleContext& context) {
  if (UsesFastDepth(t, context.precision)) return FastSampleDepth(t.fast, e1, e2, context.format);
  return SampleDepth(t, sx, sy, context.subpixel_bits, context.format);
}

/// Perspective-correct barycentrics (of the original triangle) at a covered
/// sample with unbiased edge values e0, e1, e2, in a fixed operation order
/// that every kernel reproduces.
glm::dvec3 PerspectiveBary(const RasterTriangle& triangle, std::int64_t e0, std::int64_t e1,
                           std::int64_t e2);

/// Rasterizes one triangle of instance `mesh_id`; returns the number of
/// samples that passed the depth test and were written.
std::int64_t RasterizeTriangle(const RasterTriangle& triangle, std::uint32_t mesh_id,
                               const SampleContext& context, const SampleTargets& targets);

/// Pixels [x0, x1] x [y0, y1], inclusive.
struct PixelRect {
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1;
};

/// RasterizeTriangle restricted to the pixels of `rect` (inside the
/// triangle's box and the viewport), in the same order and arithmetic: the
/// tiled engine's path for triangles that cover few samples of a tile.
std::int64_t RasterizeTriangleRect(const RasterTriangle& triangle, std::uint32_t mesh_id,
                                   const SampleContext& context, const SampleTargets& targets,
                                   const PixelRect& rect);

}  // namespace tessera::raster::detail
