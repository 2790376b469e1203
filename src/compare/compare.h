// compare: sample-by-sample diff of two VisibilityBuffers (raster vs truth),
// every mismatch classified, depth error statistics and an error image. It
// reads the scene's geometry to explain mismatches, never how either buffer
// was produced.
#pragma once

#include <cstdint>
#include <vector>

#include "core/core.h"
#include "scene/scene.h"

namespace tessera::compare {

enum class SampleClass : std::uint8_t {
  kAgree,        ///< same mesh and primitive (or both empty)
  kEdge,         ///< within the vertex-snapping band of an edge of either triangle
  kDepthTie,     ///< both surfaces (or the one seen and the far plane) within
                 ///< the depth format's resolution here
  kUnexplained,  ///< a bug
};

struct Report {
  std::int64_t samples = 0;
  std::int64_t agree = 0;
  std::int64_t edge = 0;
  std::int64_t depth_tie = 0;
  std::int64_t unexplained = 0;
  /// Depth error |raster - truth| in window-depth units over samples where
  /// both hit the same primitive.
  std::int64_t depth_samples = 0;
  double depth_error_max = 0.0;
  double depth_error_rms = 0.0;
  std::vector<SampleClass> classes;  ///< one per sample, VisibilityBuffer order
};

/// Compares `raster` against `truth` (same size, pattern and depth format,
/// the scene's size; otherwise Error). `options` supplies subpixel_bits (the
/// edge band is 2^-(subpixel_bits+1)·√2 px) and the depth format, which must
/// be the buffers'. Classes are defined in docs/verification.md.
Report CompareBuffers(const VisibilityBuffer& raster, const VisibilityBuffer& truth,
                      const scene::Scene& scene, const RenderOptions& options);

/// One colour per pixel: agree black/grey, edge yellow, depth tie blue,
/// unexplained red (the worst class among the pixel's samples wins).
Image ErrorImage(const Report& report, const VisibilityBuffer& buffer);

}  // namespace tessera::compare
