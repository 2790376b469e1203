// raster: the image-space z-buffer. This header exposes the scalar reference
// rasterizer, the oracle every faster engine must match bit for bit:
// vertex transform → frustum cull by outcodes → homogeneous clip (near/far,
// guard band only when snapping would overflow) → snap to the sub-pixel grid
// → backface / zero-area cull → edge functions in 64-bit integers with the
// top-left rule → depth test (ties keep the earlier triangle).
#pragma once

#include "core/core.h"
#include "scene/scene.h"

namespace tessera::raster {

/// Renders every instance of `scene` into `out` (reset to the scene's size,
/// `pattern` and options.depth first), in submission order: instances in
/// order, triangles in index order. Counts every triangle by fate in
/// `stats.counts`:
///   triangles.input, triangles.culled.frustum, triangles.culled.backface,
///   triangles.culled.zero_area, triangles.culled.small, triangles.clipped,
///   triangles.rasterized, samples.written (depth test passed)
/// and times `stats.timings_ms` raster.vertex, raster.setup, raster.tiles.
void RasterizeReference(const scene::Scene& scene, const RenderOptions& options,
                        const SamplePattern& pattern, VisibilityBuffer& out, Stats& stats);

}  // namespace tessera::raster
