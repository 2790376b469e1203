// The commands: load the scene with the command line's overrides, call the
// api, print a human summary to stdout (progress to stderr) and write files.
// Outputs are written only after all work succeeded.
#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <iostream>
#include <limits>
#include <vector>

#include <unistd.h>

#include "api/api.h"
#include "cli/cli.h"
#include "io/io.h"

namespace tessera::cli {

namespace {

/// Progress to stderr, so stdout stays clean for tables.
class Progress {
 public:
  explicit Progress(bool quiet) : quiet_(quiet) {}
  void Say(const std::string& line) const {
    if (quiet_) return;
    std::fflush(stdout);  // keep the order of stdout and stderr when both are one pipe
    std::cerr << "tessera: " << line << "\n";
  }

 private:
  bool quiet_;
};

}  // namespace

RenderOptions ParseOptions(const CommonArgs& a, const scene::Scene* s) {
  RenderOptions o;
  if (a.engine != "default") {
    const auto engine = ParseEngine(a.engine);
    if (!engine) Fail("--engine", "'" + a.engine + "' is not reference or tiled");
    o.engine = *engine;
  }
  const std::optional<Isa> isa = ParseIsa(a.isa);
  if (!isa) {
    Fail("--isa", "'" + a.isa + "' is not auto, scalar, sse4, avx2 or avx512");
  }
  o.isa = *isa;
  const auto depth = ParseDepthFormat(a.depth);
  if (!depth) Fail("--depth", "unknown depth format '" + a.depth +
                                  "' (expected f32-reversed, f32, u24 or u16)");
  o.depth = *depth;
  if (a.subpixel_bits != 4 && a.subpixel_bits != 8 && a.subpixel_bits != 12 &&
      a.subpixel_bits != 16) {
    Fail("--subpixel-bits", std::to_string(a.subpixel_bits) + " is not one of 4, 8, 12, 16");
  }
  o.subpixel_bits = a.subpixel_bits;
  const auto cull = ParseCull(a.cull);
  if (!cull) Fail("--cull", "'" + a.cull +
                                "' is not none or a set of frustum,backface,small,occlusion");
  o.cull = *cull;
  if (a.front_face != "ccw" && a.front_face != "cw") {
    Fail("--front-face", "'" + a.front_face + "' is not ccw or cw");
  }
  o.front_face = a.front_face == "ccw" ? FrontFace::kCcw : FrontFace::kCw;
  if (a.threads < 0) Fail("--threads", "must be 0 (all) or positive");
  o.threads = a.threads;
  if (a.tile_px < 8 || a.tile_px > 1024) Fail("--tile", "must be within 8..1024 pixels");
  o.tile_px = a.tile_px;
  o.robust_truth = !a.no_robust;
  if (a.method) {
    const auto method = ParseMethod(*a.method);
    if (!method) {
      Fail("--method", "'" + *a.method +
                           "' is not zbuffer, abuffer, painter, bsp, warnock or hidden-line");
    }
    o.method = *method;
  } else if (s != nullptr && s->method) {
    o.method = *s->method;
  }
  if (a.precision) {
    const auto precision = ParsePrecision(*a.precision);
    if (!precision) Fail("--precision", "'" + *a.precision + "' is not fast or exact");
    o.precision = *precision;
  } else if (s != nullptr && s->precision) {
    o.precision = *s->precision;
  }
  if (a.samples && !SamplePattern::Standard(*a.samples)) {
    Fail("--samples", std::to_string(*a.samples) + " is not one of 1, 2, 4, 8, 16, 32, 64");
  }
  if (a.samples) {
    o.samples = *a.samples;
  } else if (s != nullptr && s->samples) {
    o.samples = *s->samples;
  }
  o.depth_test = !a.no_depth_test;
  o.hierarchical_depth = !a.no_hiz;
  if (a.abuffer_budget && (*a.abuffer_budget < 1 || *a.abuffer_budget > 1024)) {
    Fail("--abuffer-budget", "must be 1..1024 fragments per pixel");
  }
  if (a.abuffer_budget) {
    o.abuffer_budget = *a.abuffer_budget;
  } else if (s != nullptr && s->abuffer_budget) {
    o.abuffer_budget = *s->abuffer_budget;
  }
  if (a.abuffer_order) {
    const auto order = ParseABufferOrder(*a.abuffer_order);
    if (!order) Fail("--abuffer-order", "'" + *a.abuffer_order + "' is not exact or zmin");
    o.abuffer_order = *order;
  } else if (s != nullptr && s->abuffer_order) {
    o.abuffer_order = *s->abuffer_order;
  }
  return o;
}

shade::Shading ParseShadingArg(const std::string& text, const scene::Scene* s) {
  if (text.empty()) {
    if (s == nullptr || s->shading.empty()) return shade::Shading::kFlat;
    const auto from_scene = shade::ParseShading(s->shading);
    if (!from_scene) Fail(s->source.string(), "unknown shading '" + s->shading + "'");
    return *from_scene;
  }
  const auto shading = shade::ParseShading(text);
  if (!shading) {
    Fail("--shading", "'" + text + "' is not none, ambient, flat, gouraud or phong");
  }
  return *shading;
}

scene::Scene LoadWithOverrides(const CommonArgs& a, Stats& load_stats) {
  scene::LoadOptions load;
  load.drop_nonfinite = a.drop_nonfinite;
  scene::Scene s = scene::LoadScene(a.scene_path, load, load_stats);
  if (a.width) s.width = *a.width;
  if (a.height) s.height = *a.height;
  scene::ValidateCamera(s.camera, s.width, s.height, a.scene_path);
  if (const auto it = load_stats.counts.find("load.dropped_nonfinite");
      it != load_stats.counts.end() && it->second > 0) {
    std::cerr << "tessera: warning: " << a.scene_path << ": dropped " << it->second
              << " triangles with non-finite vertices (--drop-nonfinite)\n";
  }
  return s;
}

namespace {

std::int64_t CountTriangles(const scene::Scene& s) {
  std::int64_t n = 0;
  for (const scene::Instance& inst : s.instances) n += s.meshes[inst.mesh].num_triangles();
  return n;
}

/// Stats file: the frame's stats plus options, loading kept separate.
void WriteStats(const std::string& path, const api::Frame& frame, const Stats& load_stats,
                const RenderOptions& options, const std::vector<double>& frames_ms = {}) {
  if (path.empty()) return;
  nlohmann::json j = io::StatsToJson(frame.stats);
  j["options"] = api::OptionsJson(options);
  j["load"] = io::StatsToJson(load_stats);
  if (!frames_ms.empty()) j["frames_ms"] = frames_ms;
  io::WriteJson(path, j);
}

/// The median of the frames after the first (the warm ones); the first
/// frame's time when there is no other.
double WarmMedianMs(std::vector<double> frames_ms) {
  if (frames_ms.size() > 1) frames_ms.erase(frames_ms.begin());
  std::sort(frames_ms.begin(), frames_ms.end());
  const std::size_t n = frames_ms.size();
  return n % 2 == 1 ? frames_ms[n / 2] : 0.5 * (frames_ms[n / 2 - 1] + frames_ms[n / 2]);
}

std::string Describe(const scene::Scene& s, const RenderOptions& o) {
  char line[256];
  const Precision precision = ContractOf(o);
  std::snprintf(line, sizeof line, "%dx%d, %" PRId64 " triangles, depth %s (%s), "
                "%d sub-pixel bits, cull %s", s.width, s.height, CountTriangles(s),
                std::string(ToString(o.depth)).c_str(), std::string(ToString(precision)).c_str(),
                o.subpixel_bits, CullToString(o.cull).c_str());
  return line;
}

double Ms(const Stats& stats, const std::string& key) {
  const auto it = stats.timings_ms.find(key);
  return it == stats.timings_ms.end() ? 0.0 : it->second;
}

void PrintABuffer(const api::ABufferVerification& a) {
  const compare::ABufferReport& r = a.report;
  std::printf("  A-buffer: %" PRId64 " of %" PRId64 " pixels approximated (overflow), %" PRId64
              " differing samples there\n", r.approximated_pixels, r.pixels,
              r.approximated_samples);
  const auto channels = [](const char* name, const glm::dvec4& c) {
    std::printf("  colour error %-5s r %.3g  g %.3g  b %.3g  a %.3g\n", name, c.r, c.g, c.b, c.a);
  };
  channels("max", r.colour_error_max);
  channels("rms", r.colour_error_rms);
  if (a.colour_bound_applies) {
    std::printf("  colour bound k/n x %.3g: %" PRId64 " pixels beyond it (worst %.3g of it)\n",
                a.colour_max, r.colour_bound_exceeded, r.colour_bound_ratio_max);
  } else {
    std::printf("  colour bound: not checked (%s shading varies within a primitive)\n",
                std::string(shade::ToString(a.shading)).c_str());
  }
}

void PrintTable(const api::Verification& v) {
  const compare::Report& r = v.report;
  const auto row = [&](const char* name, std::int64_t n) {
    std::printf("  %-12s %12" PRId64 "  %8.4f%%\n", name, n,
                r.samples ? 100.0 * static_cast<double>(n) / r.samples : 0.0);
  };
  std::printf("  %-12s %12s  %9s\n", "class", "samples", "share");
  row("agree", r.agree);
  row("edge", r.edge);
  row("depth_tie", r.depth_tie);
  if (r.pixel_order > 0) row("pixel_order", r.pixel_order);
  row("unexplained", r.unexplained);
  std::printf("  %-12s %12" PRId64 "\n", "total", r.samples);
  std::printf("  depth error on the same primitive: max %.3g, rms %.3g over %" PRId64
              " samples\n", r.depth_error_max, r.depth_error_rms, r.depth_samples);
  if (v.culling_changed_samples > 0) {
    std::printf("  backface culling changes %" PRId64 " samples against unculled truth\n",
                v.culling_changed_samples);
  }
  if (v.abuffer) PrintABuffer(*v.abuffer);
  std::printf("  raster %.1f ms; truth: BVH build %.1f ms, trace %.1f ms; compare %.1f ms\n",
              Ms(v.raster.stats, "frame"), Ms(v.truth.stats, "truth.build"),
              Ms(v.truth.stats, "truth.trace") + Ms(v.truth.stats, "truth.layers"),
              Ms(v.stats, "compare"));
}

// A-buffer verification passes when no colour exceeds its bound (where the
// bound applies) as well as no sample being unexplained.
bool ColourWithinBound(const api::Verification& v) {
  return !v.abuffer || !v.abuffer->colour_bound_applies ||
         v.abuffer->report.colour_bound_exceeded == 0;
}

}  // namespace

namespace {

/// render and truth differ only in which visibility they compute.
int RunImageCommand(const RenderArgs& args, bool ray_cast) {
  const Progress progress(args.common.quiet);
  if (args.repeat < 1) Fail("--repeat", "must be 1 or more frames");
  ParseOptions(args.common);  // bad flags fail before the scene loads
  ParseShadingArg(args.common.shading);
  Stats load_stats;
  const scene::Scene s = LoadWithOverrides(args.common, load_stats);
  const RenderOptions options = ParseOptions(args.common, &s);
  const shade::Shading shading = ParseShadingArg(args.common.shading, &s);
  progress.Say(std::string(ray_cast ? "ray casting " : "rendering ") + args.common.scene_path +
               " (" + Describe(s, options) + ")");
  if (!ray_cast && options.method == Method::kHiddenLine &&
      std::filesystem::path(args.output).extension() == ".svg") {
    if (args.repeat > 1) Fail("--repeat", "times raster frames; an SVG is drawn once");
    api::Frame vectors;
    api::WriteHiddenLineSvg(args.output, s, options, vectors.stats);
    vectors.stats.info["method"] = std::string(ToString(options.method));
    WriteStats(args.common.stats_path, vectors, load_stats, options);
    char line[160];
    std::snprintf(line, sizeof line, "frame %.1f ms, %lld edges", Ms(vectors.stats, "frame"),
                  static_cast<long long>(vectors.stats.counts["hidden_line.edges"]));
    progress.Say(std::string(line) + "; wrote " + args.output);
    return kExitOk;
  }
  api::Frame frame;
  std::vector<double> frames_ms;
  if (ray_cast) {
    frame = api::Truth(s, options, (options.cull & kCullBackface) != 0);
  } else {
    // One renderer and one frame for every repetition: the first pays for
    // allocating and faulting in the frame's memory, the others reuse it.
    const api::Renderer renderer(options);
    for (int i = 0; i < args.repeat; ++i) {
      renderer.Render(s, frame);
      frames_ms.push_back(Ms(frame.stats, "frame"));
    }
  }
  api::WriteImage(args.output, frame, s, {shading, {}, options.threads});
  WriteStats(args.common.stats_path, frame, load_stats, options,
             args.repeat > 1 ? frames_ms : std::vector<double>{});
  char line[200];
  if (ray_cast) {
    std::snprintf(line, sizeof line, "BVH build %.1f ms, trace %.1f ms",
                  Ms(frame.stats, "truth.build"), Ms(frame.stats, "truth.trace"));
  } else if (args.repeat > 1) {
    std::snprintf(line, sizeof line, "%d frames: first %.1f ms, warm median %.1f ms",
                  args.repeat, frames_ms.front(), WarmMedianMs(frames_ms));
  } else {
    std::snprintf(line, sizeof line, "frame %.1f ms", Ms(frame.stats, "frame"));
  }
  progress.Say(std::string(line) + "; wrote " + args.output);
  return kExitOk;
}

}  // namespace

int RunRender(const RenderArgs& args) { return RunImageCommand(args, false); }

int RunTruth(const RenderArgs& args) { return RunImageCommand(args, true); }

int RunVerify(const VerifyArgs& args) {
  const Progress progress(args.common.quiet);
  ParseOptions(args.common);  // bad flags fail before the scene loads
  ParseShadingArg(args.common.shading);
  if (args.max_unexplained < 0) Fail("--max-unexplained", "must be 0 or more");
  Stats load_stats;
  const scene::Scene s = LoadWithOverrides(args.common, load_stats);
  const RenderOptions options = ParseOptions(args.common, &s);
  const shade::Shading shading = ParseShadingArg(args.common.shading, &s);
  progress.Say("verifying " + args.common.scene_path + " (" + Describe(s, options) + ")");
  const api::Verification v = options.method == Method::kABuffer
                                   ? api::VerifyABuffer(s, options, shading)
                                   : api::Verify(s, options);

  if (!args.json_path.empty()) io::WriteJson(args.json_path, api::ReportJson(v, s, options));
  WriteStats(args.common.stats_path, v.raster, load_stats, options);
  if (!args.output.empty()) {
    api::WriteImage(args.output, v.raster, s, {shading, {}, options.threads});
  }
  if (!args.error_image.empty()) {
    const Image errors = compare::ErrorImage(v.report, v.raster.visibility);
    if (args.error_image.ends_with(".exr")) {
      io::WriteExr(args.error_image, errors, v.raster.visibility);
    } else {
      io::WritePng(args.error_image, errors);
    }
  }
  if (!args.common.quiet) {
    std::printf("verify %s (%s)\n", args.common.scene_path.c_str(), Describe(s, options).c_str());
    PrintTable(v);
  }
  const bool pass = v.report.unexplained <= args.max_unexplained && ColourWithinBound(v);
  std::printf("verify: %s (%" PRId64 " unexplained, allowed %lld%s)\n", pass ? "PASS" : "FAIL",
              v.report.unexplained, args.max_unexplained,
              ColourWithinBound(v) ? "" : "; colour beyond its bound");
  return pass ? kExitOk : kExitVerifyFailed;
}

int RunGen(const std::string& name, const std::string& output, bool list) {
  if (list || name.empty()) {
    for (const std::string& n : scene::WorkloadNames()) std::printf("%s\n", n.c_str());
    if (!list) Fail("gen", "give a workload name (listed above) and -o FILE.ply");
    return kExitOk;
  }
  if (output.empty()) Fail("gen", "missing -o FILE.ply");
  std::cerr << "tessera: generating " << name << "\n";
  Stats stats;
  scene::WriteWorkloadPly(name, output, stats);
  std::printf("wrote %s: %lld vertices, %lld triangles\n", output.c_str(),
              static_cast<long long>(stats.counts["gen.vertices"]),
              static_cast<long long>(stats.counts["gen.triangles"]));
  return kExitOk;
}

namespace {

void PrintMeshInfo(const scene::Mesh& m) {
  glm::dvec3 lo(std::numeric_limits<double>::infinity());
  glm::dvec3 hi = -lo;
  for (std::size_t i = 0; i < m.num_vertices(); ++i) {
    const glm::dvec3 p(m.x[i], m.y[i], m.z[i]);
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  std::printf("  vertices   %zu\n  triangles  %zu\n  normals    %s\n", m.num_vertices(),
              m.num_triangles(), m.has_normals() ? "yes" : "no");
  if (m.num_vertices() > 0) {
    std::printf("  bounds     (%g, %g, %g) .. (%g, %g, %g)\n", lo.x, lo.y, lo.z, hi.x, hi.y,
                hi.z);
  }
  std::printf("  memory     %.1f MiB\n",
              (m.num_vertices() * (m.has_normals() ? 24.0 : 12.0) + m.indices.size() * 4.0) /
                  (1024.0 * 1024.0));
}

}  // namespace

int RunInfo(const std::string& path, bool drop_nonfinite) {
  scene::LoadOptions load;
  load.drop_nonfinite = drop_nonfinite;
  Stats stats;
  if (path.ends_with(".json")) {
    const scene::Scene s = scene::LoadScene(path, load, stats);
    std::printf("%s: scene\n  image      %dx%d\n  instances  %zu\n  meshes     %zu\n"
                "  triangles  %" PRId64 "\n", path.c_str(), s.width, s.height,
                s.instances.size(), s.meshes.size(), CountTriangles(s));
    const scene::Camera& c = s.camera;
    std::printf("  camera     eye (%g, %g, %g) target (%g, %g, %g) fov %g near %g far %g\n",
                c.eye.x, c.eye.y, c.eye.z, c.target.x, c.target.y, c.target.z, c.fov_y_deg,
                c.near, c.far);
    for (std::size_t i = 0; i < s.meshes.size(); ++i) {
      std::printf(" mesh %zu\n", i);
      PrintMeshInfo(s.meshes[i]);
    }
  } else {
    const scene::Mesh m = scene::LoadMesh(path, load, stats);
    std::printf("%s: mesh\n", path.c_str());
    PrintMeshInfo(m);
  }
  std::printf("  load       %.1f ms\n", Ms(stats, "load"));
  return kExitOk;
}

}  // namespace tessera::cli
