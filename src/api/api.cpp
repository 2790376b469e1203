// Entry points: each composes the stage modules in the order DESIGN.md draws
// and records what every stage measured.
#include "api/api.h"

#include <mutex>

#include "api/detail/hidden_line.h"
#include "io/io.h"
#include "raster/raster.h"
#include "truth/truth.h"
#include "visibility/visibility.h"

namespace tessera::api {

SamplePattern PatternOf(const RenderOptions& options) {
  const std::optional<SamplePattern> pattern = SamplePattern::Standard(options.samples);
  if (!pattern) {
    Fail("samples", std::to_string(options.samples) + " samples per pixel; use 1, 2, 4, 8 or 16");
  }
  return *pattern;
}

// What a renderer keeps between frames; the mutex hands it to one Render
// call at a time.
struct Renderer::FrameMemory {
  std::mutex mutex;
  raster::TiledWorkspace tiled;
  raster::ABufferWorkspace abuffer;
};

Renderer::Renderer(const RenderOptions& options)
    : options_(options), memory_(std::make_unique<FrameMemory>()) {}
Renderer::~Renderer() = default;
Renderer::Renderer(const Renderer& other)
    : options_(other.options_), memory_(std::make_unique<FrameMemory>()) {}
Renderer& Renderer::operator=(const Renderer& other) {
  options_ = other.options_;
  return *this;
}
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

Frame Renderer::Render(const scene::Scene& scene) const {
  Frame frame;
  Render(scene, frame);
  return frame;
}

namespace {

// The tiled frame with the renderer's workspace when no other call holds it,
// else with one of its own (the output does not depend on which).
void RenderTiled(const scene::Scene& scene, const RenderOptions& options,
                 const SamplePattern& pattern, Frame& frame, std::mutex& mutex,
                 raster::TiledWorkspace& kept) {
  std::unique_lock<std::mutex> lock(mutex, std::try_to_lock);
  if (lock.owns_lock()) {
    raster::RasterizeTiled(scene, options, pattern, frame.visibility, frame.stats, kept);
  } else {
    raster::RasterizeTiled(scene, options, pattern, frame.visibility, frame.stats);
  }
}

// The A-buffer frame likewise, into the frame's fragment buffer, whose
// arrays a reused frame keeps.
void RenderABuffer(const scene::Scene& scene, const RenderOptions& options,
                   const SamplePattern& pattern, Frame& frame, std::mutex& mutex,
                   raster::ABufferWorkspace& kept) {
  FragmentBuffer& fragments = frame.fragments ? *frame.fragments : frame.fragments.emplace();
  std::unique_lock<std::mutex> lock(mutex, std::try_to_lock);
  if (lock.owns_lock()) {
    raster::RasterizeABuffer(scene, options, pattern, {&fragments, nullptr}, frame.stats, kept);
  } else {
    raster::RasterizeABuffer(scene, options, pattern, {&fragments, nullptr}, frame.stats);
  }
}

}  // namespace

void Renderer::Render(const scene::Scene& scene, Frame& frame) const {
  frame.stats = Stats{};
  if (options_.method != Method::kABuffer) frame.fragments.reset();
  const SamplePattern pattern = PatternOf(options_);
  {
    ScopedTimer frame_timer(frame.stats, "frame");
    switch (options_.method) {
      case Method::kZBuffer:
        if (options_.engine == Engine::kTiled) {
          RenderTiled(scene, options_, pattern, frame, memory_->mutex, memory_->tiled);
        } else {
          raster::RasterizeReference(scene, options_, pattern, frame.visibility, frame.stats);
          frame.stats.counts["threads"] = 1;  // the reference engine is single-threaded
        }
        break;
      case Method::kABuffer: {
        RenderABuffer(scene, options_, pattern, frame, memory_->mutex, memory_->abuffer);
        frame.visibility.width = scene.width;
        frame.visibility.height = scene.height;
        frame.visibility.pattern = pattern;
        frame.visibility.depth_format = options_.depth;
        for (auto* ids : {&frame.visibility.mesh_id, &frame.visibility.prim_id}) ids->clear();
        for (auto* values : {&frame.visibility.depth, &frame.visibility.b1, &frame.visibility.b2}) {
          values->clear();  // a reused frame's samples: this frame has none
        }
        break;
      }
      case Method::kPainter:
      case Method::kBsp:
      case Method::kWarnock:
      case Method::kHiddenLine:
        visibility::Render(scene, options_, pattern, frame.visibility, frame.stats);
        break;
    }
  }
  frame.stats.info["method"] = std::string(ToString(options_.method));
  frame.stats.info["depth"] = std::string(ToString(options_.depth));
  frame.stats.info["cull"] = CullToString(options_.cull);
}

Frame Truth(const scene::Scene& scene, const RenderOptions& options, bool cull_backfaces) {
  Frame frame;
  ScopedTimer frame_timer(frame.stats, "frame");
  truth::Tracer tracer(scene, options, frame.stats);
  tracer.Trace(PatternOf(options), cull_backfaces, frame.visibility, frame.stats);
  frame.stats.counts["threads"] = ResolveThreads(options.threads);
  return frame;
}

namespace {

std::int64_t CountDifferentSurfaces(const VisibilityBuffer& a, const VisibilityBuffer& b) {
  std::int64_t n = 0;
  for (std::size_t i = 0; i < a.num_samples(); ++i) {
    n += (a.mesh_id[i] != b.mesh_id[i] || a.prim_id[i] != b.prim_id[i]) ? 1 : 0;
  }
  return n;
}

}  // namespace

Verification Verify(const scene::Scene& scene, const RenderOptions& options) {
  if (options.method == Method::kABuffer) {
    return VerifyABuffer(scene, options, shade::ParseShading(scene.shading)
                                             .value_or(shade::Shading::kFlat));
  }
  if (options.method == Method::kHiddenLine) return detail::VerifyHiddenLine(scene, options);
  Verification v;
  v.raster = Renderer(options).Render(scene);
  const bool culls_backfaces = (options.cull & kCullBackface) != 0;
  {
    truth::Tracer tracer(scene, options, v.truth.stats);
    ScopedTimer trace_timer(v.truth.stats, "frame");
    tracer.Trace(PatternOf(options), culls_backfaces, v.truth.visibility, v.truth.stats);
    if (culls_backfaces) {
      // The same BVH without the filter: what the culling rule itself hides.
      Frame unculled;
      tracer.Trace(PatternOf(options), false, unculled.visibility, unculled.stats);
      v.culling_changed_samples =
          CountDifferentSurfaces(v.truth.visibility, unculled.visibility);
    }
  }
  v.truth.stats.counts["threads"] = ResolveThreads(options.threads);
  ScopedTimer compare_timer(v.stats, "compare");
  v.report = compare::CompareBuffers(v.raster.visibility, v.truth.visibility, scene, options);
  return v;
}

nlohmann::json OptionsJson(const RenderOptions& options) {
  return {{"engine", ToString(options.engine)},
          {"isa", ToString(options.isa)},
          {"depth", ToString(options.depth)},
          {"precision", ToString(options.precision)},
          {"subpixel_bits", options.subpixel_bits},
          {"cull", CullToString(options.cull)},
          {"front_face", options.front_face == FrontFace::kCcw ? "ccw" : "cw"},
          {"threads", options.threads},
          {"tile", options.tile_px},
          {"robust_truth", options.robust_truth},
          {"method", ToString(options.method)},
          {"samples", options.samples},
          {"depth_test", options.depth_test},
          {"hierarchical_depth", options.hierarchical_depth},
          {"abuffer_budget", options.abuffer_budget},
          {"abuffer_order", ToString(options.abuffer_order)}};
}

namespace {

nlohmann::json Channels(const glm::dvec4& c) {
  return {{"r", c.r}, {"g", c.g}, {"b", c.b}, {"a", c.a}};
}

nlohmann::json ABufferJson(const ABufferVerification& a) {
  const compare::ABufferReport& r = a.report;
  return {{"pixels", r.pixels},
          {"approximated_pixels", r.approximated_pixels},
          {"approximated_samples", r.approximated_samples},
          {"shading", shade::ToString(a.shading)},
          {"colour_max", a.colour_max},
          {"colour_error", {{"max", Channels(r.colour_error_max)},
                            {"rms", Channels(r.colour_error_rms)},
                            {"approximated_max", Channels(r.approximated_colour_error_max)}}},
          {"colour_bound", {{"applies", a.colour_bound_applies},
                            {"exceeded_pixels", r.colour_bound_exceeded},
                            {"ratio_max", r.colour_bound_ratio_max}}}};
}

}  // namespace

nlohmann::json ReportJson(const Verification& v, const scene::Scene& scene,
                          const RenderOptions& options) {
  const compare::Report& r = v.report;
  nlohmann::json report = {
      {"scene", scene.source.string()},
      {"width", scene.width},
      {"height", scene.height},
      {"samples", r.samples},
      {"agree", r.agree},
      {"edge", r.edge},
      {"depth_tie", r.depth_tie},
      {"pixel_order", r.pixel_order},
      {"unexplained", r.unexplained},
      {"depth_error",
       {{"samples", r.depth_samples}, {"max", r.depth_error_max}, {"rms", r.depth_error_rms}}},
      {"culling_changed_samples", v.culling_changed_samples},
      {"options", OptionsJson(options)},
      {"raster", io::StatsToJson(v.raster.stats)},
      {"truth", io::StatsToJson(v.truth.stats)},
      {"compare", io::StatsToJson(v.stats)},
  };
  if (v.abuffer) report["abuffer"] = ABufferJson(*v.abuffer);
  return report;
}

void WriteImage(const std::filesystem::path& path, const Frame& frame,
                const scene::Scene& scene, const shade::ShadeOptions& shading) {
  const std::string ext = path.extension().string();
  if (ext != ".png" && ext != ".exr") {
    Fail(path.string(), "unknown image format '" + ext + "' (expected .png or .exr)");
  }
  if (frame.fragments) {
    const Image image = shade::ResolveFragments(*frame.fragments, scene, shading);
    if (ext == ".png") {
      io::WritePng(path, image);
    } else {
      io::WriteExr(path, image, *frame.fragments);
    }
    return;
  }
  const Image image = shade::Shade(frame.visibility, scene, shading);
  if (ext == ".png") {
    io::WritePng(path, image);
  } else {
    io::WriteExr(path, image, frame.visibility);
  }
}

}  // namespace tessera::api
