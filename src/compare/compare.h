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
  kPixelOrder,   ///< A-buffer, zmin order: two surfaces composited in the pixel's
                 ///< order, not the sample's, where their depth intervals over
                 ///< the pixel overlap (docs/verification.md)
  kUnexplained,  ///< a bug
};

struct Report {
  std::int64_t samples = 0;
  std::int64_t agree = 0;
  std::int64_t edge = 0;
  std::int64_t depth_tie = 0;
  std::int64_t pixel_order = 0;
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
/// pixel order magenta, unexplained red (the worst class among the pixel's
/// samples wins).
Image ErrorImage(const Report& report, const VisibilityBuffer& buffer);

// ---------------------------------------------------------------------------
// A-buffer against the transparency truth (docs/verification.md)
// ---------------------------------------------------------------------------

/// The surfaces each sample sees through, front to back, as ids: sample i
/// (VisibilityBuffer order) owns entries [first[i], first[i + 1]). A list
/// ends at its first opaque surface. `approximated` has one byte per pixel
/// (1: the producer merged surfaces there) or is empty (none was).
struct SurfaceLists {
  int width = 0;
  int height = 0;
  SamplePattern pattern;
  DepthFormat depth_format = DepthFormat::kF32Reversed;
  std::vector<std::uint32_t> first;
  std::vector<std::uint32_t> mesh_id;
  std::vector<std::uint32_t> prim_id;
  std::vector<std::uint8_t> approximated;
  /// Per entry (A-buffer lists only, else empty): for an entry of a merged
  /// fragment (Fragment::merged) that fragment's nearest depth, else NaN.
  std::vector<float> merged_depth;
  std::size_t num_samples() const { return first.empty() ? 0 : first.size() - 1; }
};

/// The lists an A-buffer's fragments give each sample: the fragments whose
/// coverage has the sample's bit, in the order the sample composites them
/// (FragmentBuffer::SampleOrder), up to the first opaque one (alpha >= 1:
/// the resolve stops there), with merged_depth. Throws Error for a malformed
/// buffer.
SurfaceLists ListsOfFragments(const FragmentBuffer& fragments);

/// The two resolved images and what bounds one sample's colour: every
/// channel of every shaded surface colour lies in [0, colour_max].
struct ResolvedPair {
  const Image* abuffer = nullptr;
  const Image* truth = nullptr;
  double colour_max = 1.0;
};

struct ABufferReport {
  /// Samples whose lists differ, classified entry by entry (edge, depth
  /// tie, pixel order, unexplained); in approximated pixels only the part
  /// of each list in front of its first merged fragment is classified
  /// (docs/verification.md), the rest counted below. No depth error.
  Report coverage;
  std::int64_t pixels = 0;
  std::int64_t approximated_pixels = 0;
  std::int64_t approximated_samples = 0;  ///< differing samples in approximated pixels
  /// |abuffer - truth| per channel (RGBA) over pixels not approximated.
  glm::dvec4 colour_error_max{0.0};
  glm::dvec4 colour_error_rms{0.0};
  glm::dvec4 approximated_colour_error_max{0.0};
  /// Pixels (not approximated) whose error exceeds the bound
  /// k/n·colour_max + kColourEpsilon, k of n samples differing: any is a bug.
  std::int64_t colour_bound_exceeded = 0;
  /// Largest error / bound over the pixels checked (<= 1 when none exceeds).
  double colour_bound_ratio_max = 0.0;
};

/// Float rounding of two composites of the same layers: each layer costs a
/// few 2^-24 relative roundings per channel; 2^-16 covers 64 layers.
inline constexpr double kColourEpsilon = 1.0 / 65536.0;

/// Compares an A-buffer frame (`abuffer` lists and resolved image) with the
/// truth's per-sample layers and their composite (docs/verification.md).
/// Lists and images must match the scene's size and each other's pattern
/// and depth format (options.depth); otherwise Error.
ABufferReport CompareABuffer(const SurfaceLists& abuffer, const SurfaceLists& truth,
                             const ResolvedPair& images, const scene::Scene& scene,
                             const RenderOptions& options);

}  // namespace tessera::compare
