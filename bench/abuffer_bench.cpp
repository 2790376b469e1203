// Anti-aliasing at equal sample counts on glass, sphere_1m and soup_1m at
// 1920x1080: the A-buffer (coverage masks + fragment lists + resolve), the
// MSAA z-buffer (N depth-tested samples per pixel + box-filter shade) and the
// supersampled z-buffer (1 sample on a kx x ky larger image + the same box
// filter, as the samples of an MSAA pixel), each shaded flat, timed after
// one untimed frame (the renderer and frame reused). Counters: frame
// time split into raster_ms / resolve_ms (and raster_cpu_ms, the process's
// CPU time per frame), memory per pixel (A-buffer lists
// average and worst, z-buffer sample arrays), the process's peak RSS over the
// run, fragment insertions per second (and per core second of the tile
// stage's CPU time); label = SIMD target.
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <tuple>
#include <vector>

#include "api/api.h"
#include "detail/common.h"
#include "raster/raster.h"
#include "shade/shade.h"

namespace {

using namespace tessera;  // NOLINT: benchmark glue

constexpr int kWidth = 1920;
constexpr int kHeight = 1080;
const int kSampleCounts[] = {4, 8, 16, 32, 64};
// Bytes a z-buffer keeps per sample: depth, mesh id, prim id, b1, b2.
constexpr double kZBytesPerSample = 20.0;
// A z-buffer frame runs when its sample arrays take at most this share of
// the memory available when it starts: the shaded samples (supersampling)
// and the truth's scene take about as much again, and the machine is
// shared. 64 samples at 1080p (2.65 GB) need about 11 GB available.
constexpr double kZBufferShareOfAvailable = 0.25;

// CPU time of the process (every thread) in ms: what a frame costs without
// the time other processes of a shared machine take from its wall time.
double ProcessCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

const scene::Scene& Workload(const std::string& name) {
  static std::vector<std::pair<std::string, scene::Scene>> cache;
  for (const auto& [n, s] : cache) {
    if (n == name) return s;
  }
  scene::Scene s;
  if (name == "glass_cross") {
    // Two transparent shells that interpenetrate (alpha 0.5 and 0.6), of
    // sphere_100k: surfaces cross inside pixels along their intersection.
    s.meshes.push_back(scene::GenerateWorkload("sphere_100k"));
    for (const auto& [x, scale, opacity] :
         {std::tuple{-0.35, 0.8, 0.5f}, std::tuple{0.4, 0.7, 0.6f}}) {
      scene::Instance instance;
      instance.model = glm::dmat4(scale);
      instance.model[3] = glm::dvec4(x, 0.0, 0.0, 1.0);
      instance.material.color = {0.5f, 0.7f, 0.9f};
      instance.material.opacity = opacity;
      s.instances.push_back(instance);
    }
  } else if (name == "glass") {
    // WORKLOADS.md: sphere_100k inside three nested shells of alpha 0.3.
    s.meshes.push_back(scene::GenerateWorkload("sphere_100k"));
    for (double scale : {1.0, 1.2, 1.4, 1.6}) {
      scene::Instance instance;
      instance.model = glm::dmat4(scale);
      instance.model[3][3] = 1.0;
      if (scale == 1.0) {
        instance.material.color = {0.9f, 0.6f, 0.3f};
      } else {
        instance.material.color = {0.5f, 0.7f, 0.9f};
        instance.material.opacity = 0.3f;
      }
      s.instances.push_back(instance);
    }
  } else {
    s.meshes.push_back(scene::GenerateWorkload(name));
    s.instances.push_back(scene::Instance{});
  }
  s.width = kWidth;
  s.height = kHeight;
  cache.emplace_back(name, std::move(s));
  return cache.back().second;
}

// kABufferZmin: the A-buffer under --abuffer-order zmin, the exact order's
// baseline (the other A-buffer cases run the default, exact).
enum class Kind { kABuffer, kMsaa, kSupersample, kABufferZmin };

bool IsABuffer(Kind kind) { return kind == Kind::kABuffer || kind == Kind::kABufferZmin; }

ABufferOrder OrderOf(Kind kind) {
  return kind == Kind::kABufferZmin ? ABufferOrder::kZmin : ABufferOrder::kExact;
}

// Supersampling grid of n samples: kx × ky with kx >= ky.
void Grid(int n, int& kx, int& ky) {
  ky = 1;
  while (ky * ky * 4 <= n) ky *= 2;
  kx = n / ky;
}

// Box-filters a kx × ky supersampled image down to the frame size.
Image Downsample(const Image& big, int kx, int ky) {
  Image out{big.width / kx, big.height / ky, {}};
  out.pixels.resize(static_cast<std::size_t>(out.width) * out.height);
  for (int y = 0; y < out.height; ++y) {
    for (int x = 0; x < out.width; ++x) {
      glm::dvec4 sum(0.0);
      for (int j = 0; j < ky; ++j) {
        for (int i = 0; i < kx; ++i) sum += glm::dvec4(big.at(x * kx + i, y * ky + j));
      }
      out.at(x, y) = glm::vec4(sum / static_cast<double>(kx * ky));
    }
  }
  return out;
}

// Error against the Embree all-hits truth is measured on the same workload
// at a quarter of the width and height (1/16 of the 1080p pixels, the same
// camera): tracing every layer of 64 samples per pixel at 1080p would take
// longer than the whole benchmark.
constexpr int kErrorWidth = kWidth / 4;
constexpr int kErrorHeight = kHeight / 4;

struct ErrorCounters {
  double coverage = 0.0;    ///< fraction of samples whose surface list / front surface differs
  double colour_rms = 0.0;  ///< over the pixels' RGB channels
  double colour_max = 0.0;
};

void ImageError(const Image& a, const Image& b, ErrorCounters& e) {
  double sum = 0.0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      const double d = std::abs(double(a.pixels[i][c]) - double(b.pixels[i][c]));
      sum += d * d;
      e.colour_max = std::max(e.colour_max, d);
    }
  }
  e.colour_rms = a.pixels.empty() ? 0.0 : std::sqrt(sum / (3.0 * a.pixels.size()));
}

// Samples whose front surface (mesh, primitive) differs, as a fraction.
double FrontSurfaceError(const VisibilityBuffer& a, const VisibilityBuffer& b) {
  std::int64_t differ = 0;
  for (std::size_t i = 0; i < a.mesh_id.size(); ++i) {
    differ += a.mesh_id[i] != b.mesh_id[i] || a.prim_id[i] != b.prim_id[i];
  }
  return a.mesh_id.empty() ? 0.0 : static_cast<double>(differ) / a.mesh_id.size();
}

// The method's frame on the error-size scene against the truth composite at
// the same sample positions: the pattern's for the A-buffer and MSAA (the
// A-buffer's verification traces those), the kx × ky grid's pixel centres for
// supersampling (the truth of a 1-sample frame of the large image, box
// filtered as the frame is).
ErrorCounters MeasureError(Kind kind, const scene::Scene& base, int samples, int kx, int ky,
                           int budget) {
  scene::Scene s = base;
  s.width = kErrorWidth * kx;
  s.height = kErrorHeight * ky;
  RenderOptions options;
  options.method = Method::kABuffer;
  options.samples = kind == Kind::kSupersample ? 1 : samples;
  options.abuffer_budget = budget;
  options.abuffer_order = OrderOf(kind);
  const shade::Shading flat = shade::Shading::kFlat;
  const api::Verification v = api::VerifyABuffer(s, options, flat);
  ErrorCounters e;
  if (IsABuffer(kind)) {
    const compare::Report& r = v.abuffer->report.coverage;
    e.coverage = r.samples ? 1.0 - static_cast<double>(r.agree) / r.samples : 0.0;
    ImageError(v.abuffer->abuffer_image, v.abuffer->truth_image, e);
    return e;
  }
  options.method = Method::kZBuffer;
  const api::Frame z = api::Renderer(options).Render(s);
  e.coverage = FrontSurfaceError(z.visibility, v.truth.visibility);
  Image image = shade::Shade(z.visibility, s, flat);
  Image truth = v.abuffer->truth_image;
  if (kx * ky > 1) {
    image = Downsample(image, kx, ky);
    truth = Downsample(truth, kx, ky);
  }
  ImageError(image, truth, e);
  return e;
}

void BM_AntiAlias(benchmark::State& state, Kind kind, const std::string& name, int samples) {
  scene::Scene s = Workload(name);
  int kx = 1, ky = 1;
  if (kind == Kind::kSupersample) Grid(samples, kx, ky);
  s.width = kWidth * kx;
  s.height = kHeight * ky;
  const int z_samples = kind == Kind::kMsaa ? samples : 1;
  const double z_bytes = static_cast<double>(s.width) * s.height * z_samples * kZBytesPerSample;
  const double available = bench::AvailableMemoryBytes();
  if (!IsABuffer(kind) && available > 0 && z_bytes > kZBufferShareOfAvailable * available) {
    char why[128];
    std::snprintf(why, sizeof why, "z-buffer of %.2f GB skipped: %.1f GB of memory available",
                  z_bytes / 1e9, available / 1e9);
    state.SkipWithError(why);
    return;
  }
  RenderOptions options;
  options.method = IsABuffer(kind) ? Method::kABuffer : Method::kZBuffer;
  options.samples = kind == Kind::kSupersample ? 1 : samples;
  options.abuffer_order = OrderOf(kind);
  options.abuffer_budget = 32;  // the command line's default (cli.h): glass does not overflow
  const api::Renderer renderer(options);
  const shade::ShadeOptions shading{shade::Shading::kFlat, {}, 0};
  api::Frame frame;
  double raster_ms = 0, resolve_ms = 0, raster_cpu_ms = 0;
  bench::ResetPeakRss();
  // One frame before the timed ones: a renderer's first frame also grows
  // the memory it keeps (its workspaces and the frame's buffers, touched
  // page by page), which every later frame reuses. The timed frames are the
  // ones a render loop sustains; peak memory includes the first.
  renderer.Render(s, frame);
  for (auto _ : state) {
    Stats timing;
    {
      const double cpu_start = ProcessCpuMs();
      ScopedTimer t(timing, "raster");
      renderer.Render(s, frame);  // reuses the previous frame's buffers
      raster_cpu_ms += ProcessCpuMs() - cpu_start;
    }
    Image image;
    {
      ScopedTimer t(timing, "resolve");
      if (frame.fragments) {
        image = shade::ResolveFragments(*frame.fragments, s, shading);
      } else {
        image = shade::Shade(frame.visibility, s, shading);
        if (kx * ky > 1) image = Downsample(image, kx, ky);
      }
    }
    benchmark::DoNotOptimize(image.pixels.data());
    raster_ms += timing.timings_ms["raster"];
    resolve_ms += timing.timings_ms["resolve"];
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["raster_ms"] = raster_ms / n;
  state.counters["raster_cpu_ms"] = raster_cpu_ms / n;
  state.counters["resolve_ms"] = resolve_ms / n;
  state.counters["peak_rss_mb"] = bench::PeakRssBytes() / 1e6;
  const double pixels = static_cast<double>(kWidth) * kHeight;
  if (frame.fragments) {
    const auto& c = frame.stats.counts;
    state.counters["bytes_per_pixel_avg"] = c.at("abuffer.memory.bytes") / pixels;
    state.counters["bytes_per_pixel_worst"] =
        static_cast<double>(c.at("abuffer.memory.worst_pixel_bytes"));
    state.counters["fragments"] = static_cast<double>(c.at("abuffer.fragments"));
    state.counters["overflow_pixels"] = static_cast<double>(c.at("abuffer.overflow_pixels"));
    // The exact order's per-sample depths (docs/abuffer.md).
    state.counters["crossing_pixels"] = static_cast<double>(c.at("abuffer.crossing_pixels"));
    state.counters["samples_ordered"] = static_cast<double>(c.at("abuffer.samples_ordered"));
    state.counters["crossing_bytes"] = static_cast<double>(c.at("abuffer.memory.crossing_bytes"));
    state.counters["insertions_per_s"] = benchmark::Counter(
        static_cast<double>(c.at("abuffer.insertions")) * n, benchmark::Counter::kIsRate);
    // Per core: the insertions happen in the tile stage, on every thread;
    // its CPU time summed over them (raster.tiles_cpu), which other load on
    // a shared machine does not inflate as it does wall time × threads.
    const double tiles_cpu_s = frame.stats.timings_ms["raster.tiles_cpu"] / 1e3;
    if (tiles_cpu_s > 0.0) {
      state.counters["insertions_per_core_s"] =
          static_cast<double>(c.at("abuffer.insertions")) / tiles_cpu_s;
      state.counters["tiles_cpu_ms"] = tiles_cpu_s * 1e3;
    }
  } else {
    state.counters["bytes_per_pixel_avg"] = z_bytes / pixels;
    state.counters["bytes_per_pixel_worst"] = z_bytes / pixels;
  }
  state.counters["threads"] = static_cast<double>(frame.stats.counts["threads"]);
  // The last frame's stages (a frame after the first: renderer and frame
  // reused), for where the raster time goes.
  for (const char* stage : {"setup", "bin", "tiles", "gather"}) {
    const auto t = frame.stats.timings_ms.find(std::string("raster.") + stage);
    if (t != frame.stats.timings_ms.end()) state.counters[std::string(stage) + "_ms"] = t->second;
  }
  const ErrorCounters error = MeasureError(kind, s, samples, kx, ky, options.abuffer_budget);
  state.counters["coverage_error"] = error.coverage;
  state.counters["colour_rms"] = error.colour_rms;
  state.counters["colour_max"] = error.colour_max;
  state.SetLabel(frame.stats.info["isa"]);
}

void Register() {
  const char* kinds[] = {"ABuffer", "Msaa", "Supersample"};
  for (const std::string name : {"glass", "sphere_1m", "soup_1m"}) {
    // The 1-sample z-buffer: the baseline of the cost targets.
    benchmark::RegisterBenchmark(("BM_ZBuffer/" + name + "/samples:1").c_str(), BM_AntiAlias,
                                 Kind::kMsaa, name, 1)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    for (int k = 0; k < 3; ++k) {
      for (int n : kSampleCounts) {
        const std::string label =
            std::string("BM_") + kinds[k] + "/" + name + "/samples:" + std::to_string(n);
        benchmark::RegisterBenchmark(label.c_str(), BM_AntiAlias, static_cast<Kind>(k), name, n)
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
      }
    }
  }
  // The exact order against zmin, at 16 samples, in one run (with
  // --benchmark_enable_random_interleaving their repetitions alternate): on
  // glass (no surface crosses another in a pixel) what the crossing test
  // costs, on glass_cross what ordering its crossing pixels per sample costs.
  for (const std::string name : {"glass", "glass_cross"}) {
    for (Kind k : {Kind::kABuffer, Kind::kABufferZmin}) {
      const std::string label =
          std::string(k == Kind::kABuffer ? "BM_OrderExact/" : "BM_OrderZmin/") + name +
          "/samples:16";
      benchmark::RegisterBenchmark(label.c_str(), BM_AntiAlias, k, name, 16)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  return tessera::bench::Main(argc, argv, "abuffer_bench", Register);
}
