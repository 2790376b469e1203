// api: the library's entry points. Render (raster → VisibilityBuffer → image),
// Truth (Embree → VisibilityBuffer), Verify (both, compared sample by sample).
// The CLI, tests and benchmarks call these; nothing here parses arguments.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "compare/compare.h"
#include "core/core.h"
#include "scene/scene.h"
#include "shade/shade.h"

namespace tessera::api {

/// The sample pattern of options.samples (SamplePattern::Standard); throws
/// Error for an unsupported count.
SamplePattern PatternOf(const RenderOptions& options);

/// One frame's visibility and what it cost. An A-buffer frame
/// (Method::kABuffer) holds its fragment lists in `fragments`; its
/// `visibility` then has the frame's size and pattern but no samples.
struct Frame {
  VisibilityBuffer visibility;
  Stats stats;
  std::optional<FragmentBuffer> fragments;
};

/// Renders scenes with fixed options: options.method chooses the visibility
/// method (z-buffer engines in raster/, object-space methods in visibility/),
/// options.samples the sample pattern. The renderer keeps the tiled engine's
/// and the A-buffer's frame memory between frames; Render may be called from
/// several threads at once: one call at a time uses the kept memory, a
/// concurrent call uses memory of its own for that frame. Either way the
/// frame is the same.
class Renderer {
 public:
  explicit Renderer(const RenderOptions& options);
  ~Renderer();
  /// Copies the options; the copy keeps frame memory of its own.
  Renderer(const Renderer& other);
  Renderer& operator=(const Renderer& other);
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  /// Rasterizes `scene`; stats carry timings_ms.frame (every stage, no
  /// loading), triangle counts by fate and the options used.
  Frame Render(const scene::Scene& scene) const;
  /// The same frame, rendered into `frame` (its previous contents are
  /// replaced, the storage of its visibility buffer, or of its fragment
  /// lists for the A-buffer, is kept when large enough): a loop rendering
  /// frame after frame into one Frame allocates
  /// and faults in no per-sample memory after the first. If Render throws,
  /// `frame` holds no surface of the failed scene that a caller may rely on.
  void Render(const scene::Scene& scene, Frame& frame) const;
  const RenderOptions& options() const { return options_; }

 private:
  struct FrameMemory;
  RenderOptions options_;
  std::unique_ptr<FrameMemory> memory_;
};

/// Ground truth by ray casting every sample of the scene with Embree.
/// `cull_backfaces` applies the rasterizer's backface rule to the rays.
Frame Truth(const scene::Scene& scene, const RenderOptions& options, bool cull_backfaces);

/// What the verification of an A-buffer frame (Method::kABuffer) adds: its
/// lists and resolved colour against the transparency truth (every surface
/// along each sample's ray, composited), docs/verification.md.
struct ABufferVerification {
  compare::ABufferReport report;
  shade::Shading shading = shade::Shading::kFlat;
  double colour_max = 0.0;            ///< largest shaded channel of any surface of either side
  bool colour_bound_applies = false;  ///< colour constant per primitive (none, ambient, flat)
  Image abuffer_image;                ///< the A-buffer's resolve
  Image truth_image;                  ///< the truth's composite
};

/// Raster and truth of one scene, compared.
struct Verification {
  Frame raster;
  Frame truth;
  compare::Report report;
  /// Samples whose visible surface changes when backface culling is applied to
  /// the truth (0 when options do not cull back faces): how much the culling
  /// mode itself alters what is seen.
  std::int64_t culling_changed_samples = 0;
  Stats stats;  ///< truth build/trace and compare timings
  /// Method::kABuffer only. `report` is then its coverage report, `raster`
  /// and `truth` visibility the front surface of each sample of either side.
  std::optional<ABufferVerification> abuffer;
};
/// Method::kABuffer goes to VerifyABuffer with the scene's "shading" (flat
/// when it names none).
Verification Verify(const scene::Scene& scene, const RenderOptions& options);
/// The A-buffer frame against the transparency truth, both shaded with
/// `shading`. Throws Error unless options.method is kABuffer.
Verification VerifyABuffer(const scene::Scene& scene, const RenderOptions& options,
                           shade::Shading shading);

/// The verify report: samples, agree, edge, depth_tie, unexplained, depth
/// error, culling changes, options and timings.
nlohmann::json ReportJson(const Verification& verification, const scene::Scene& scene,
                          const RenderOptions& options);

/// Options as recorded in every stats and report file.
nlohmann::json OptionsJson(const RenderOptions& options);

/// Writes the image named by `path`'s extension (.png or .exr), shading the
/// frame first (with the options' thread count; the image is the same for
/// any); an A-buffer frame is shaded per fragment and resolved
/// (shade::ResolveFragments) and its EXR carries fragment count and coverage
/// channels. Throws Error for any other extension.
void WriteImage(const std::filesystem::path& path, const Frame& frame,
                const scene::Scene& scene, const shade::ShadeOptions& shading);

/// Hidden-line removal drawn as vectors: renders the scene's visible edges
/// (hidden ones omitted or dashed) and writes them as SVG to `path`
/// atomically; stats gets what the method measured.
void WriteHiddenLineSvg(const std::filesystem::path& path, const scene::Scene& scene,
                        const RenderOptions& options, Stats& stats);

}  // namespace tessera::api
