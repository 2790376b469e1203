// End-to-end frames against peers, in one run on the same meshes, camera and
// 1920×1080 pixel centres: tessera (each Engine value, through api::Renderer),
// Embree primary rays (truth::Tracer: rtcIntersect16, coherent context; BVH
// build timed on its own) and Mesa llvmpipe (OpenGL, upload excluded). Each
// runs depth-only and with flat shading, at 1 and 2 threads. Back faces
// are culled on the closed meshes, by tessera and llvmpipe alike.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include "api/api.h"
#include "detail/common.h"
#include "shade/shade.h"
#include "truth/truth.h"
#if TESSERA_HAVE_LLVMPIPE
#include "detail/llvmpipe.h"
#endif

namespace {

using namespace tessera;

constexpr int kWidth = 1920;
constexpr int kHeight = 1080;
const char* const kWorkloads[] = {"sphere_1m", "soup_1m", "terrain_2m", "terrain_8m"};
constexpr int kNumWorkloads = 4;

// Arguments of every benchmark: mesh (index into kWorkloads), threads, shade
// (0 depth only, 1 flat).
const std::vector<std::string> kArgNames = {"mesh", "threads", "shade"};

const std::string& WorkloadName(const benchmark::State& state) {
  static const std::vector<std::string> names(std::begin(kWorkloads), std::end(kWorkloads));
  return names.at(static_cast<std::size_t>(state.range(0)));
}

const scene::Scene& CachedScene(const std::string& workload) {
  return bench::CachedWorkload(workload, kWidth, kHeight);
}

std::int64_t CountCovered(const VisibilityBuffer& vb) {
  std::int64_t n = 0;
  for (const std::uint32_t id : vb.mesh_id) n += id != kNoHit ? 1 : 0;
  return n;
}

// Pixels the scalar reference covers: the sanity yardstick of every peer.
std::int64_t ReferenceCoverage(const std::string& workload) {
  static std::map<std::string, std::int64_t> cache;
  auto it = cache.find(workload);
  if (it == cache.end()) {
    const api::Frame frame = api::Renderer(RenderOptions{}).Render(CachedScene(workload));
    it = cache.emplace(workload, CountCovered(frame.visibility)).first;
  }
  return it->second;
}

// The cull set of a workload's frames: TESSERA_BENCH_CULL when it is set;
// else the protocol of the engine's targets (docs/performance.md): back
// faces culled on the closed meshes (sphere, terrain seen from above),
// not on the soup, whose triangles face both ways; frustum and small
// always. llvmpipe culls the
// back faces exactly when tessera does.
std::uint32_t WorkloadCull(const std::string& workload) {
  const char* env = std::getenv("TESSERA_BENCH_CULL");
  if (env != nullptr && *env != '\0') return bench::CullSet();
  // Frustum and small never change the image (docs/culling.md).
  const std::uint32_t keep_image = kCullFrustum | kCullSmall;
  return workload.rfind("soup", 0) == 0 ? keep_image : keep_image | kCullBackface;
}

RenderOptions Options(const benchmark::State& state, Engine engine) {
  RenderOptions options;
  options.engine = engine;
  options.threads = static_cast<int>(state.range(1));
  options.cull = WorkloadCull(WorkloadName(state));
  return options;
}

// Flat shading runs with the frame's thread count, like the rasterizer.
shade::ShadeOptions FlatShading(const benchmark::State& state) {
  shade::ShadeOptions options;
  options.shading = shade::Shading::kFlat;
  options.threads = static_cast<int>(state.range(1));
  return options;
}

std::string Info(const Stats& stats, const std::string& key, const std::string& fallback) {
  const auto it = stats.info.find(key);
  return it == stats.info.end() ? fallback : it->second;
}

void Finish(benchmark::State& state, const scene::Scene& s, const std::string& label,
            std::int64_t covered) {
  state.SetLabel(WorkloadName(state) + " " + label);
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(s.meshes[0].num_triangles()));
  state.counters["triangles"] = static_cast<double>(s.meshes[0].num_triangles());
  state.counters["covered_px"] = static_cast<double>(covered);
  const double reference = static_cast<double>(ReferenceCoverage(WorkloadName(state)));
  state.counters["coverage_vs_reference"] = static_cast<double>(covered) / reference;
  // The bandwidth floor of the frame: the mesh read and a depth buffer
  // (4 bytes per pixel) written once.
  state.counters["mesh_bytes"] = static_cast<double>(bench::MeshBytes(s));
  state.counters["depth_bytes"] = 4.0 * s.width * s.height;
}

// tessera through api::Renderer; the engine actually run is read back from
// stats (a value the renderer does not dispatch yet falls back).
void RunTessera(benchmark::State& state, Engine engine) {
  const scene::Scene& s = CachedScene(WorkloadName(state));
  ReferenceCoverage(WorkloadName(state));  // outside the timed loop
  const api::Renderer renderer{Options(state, engine)};
  const bool flat = state.range(2) != 0;
  const shade::ShadeOptions shade_options = FlatShading(state);
  api::Frame frame;
  bench::StatsMean mean;
  for (auto _ : state) {
    renderer.Render(s, frame);  // reuses the previous frame's buffers
    benchmark::DoNotOptimize(frame.visibility.depth.data());
    if (flat) {
      ScopedTimer timer(frame.stats, "shade");
      const Image image = shade::Shade(frame.visibility, s, shade_options);
      benchmark::DoNotOptimize(image.pixels.data());
    }
    mean.Add(frame.stats);
  }
  mean.Report(state);
  const Stats& stats = frame.stats;
  const auto threads = stats.counts.find("threads");
  state.counters["threads_used"] =
      threads == stats.counts.end() ? 0.0 : static_cast<double>(threads->second);
  state.counters["cull_backface"] = (Options(state, engine).cull & kCullBackface) ? 1.0 : 0.0;
  const auto rasterized = stats.counts.find("triangles.rasterized");
  state.counters["rasterized"] =
      rasterized == stats.counts.end() ? 0.0 : static_cast<double>(rasterized->second);
  Finish(state, s,
         "engine=" + Info(stats, "engine", std::string(ToString(engine))) +
             " isa=" + Info(stats, "isa", "scalar"),
         CountCovered(frame.visibility));
}

void BM_Reference_Frame(benchmark::State& state) { RunTessera(state, Engine::kReference); }
void BM_Tiled_Frame(benchmark::State& state) { RunTessera(state, Engine::kTiled); }

void BM_Embree_BvhBuild(benchmark::State& state) {
  const scene::Scene& s = CachedScene(WorkloadName(state));
  const RenderOptions options = Options(state, Engine::kReference);
  Stats stats;
  for (auto _ : state) {
    truth::Tracer tracer(s, options, stats);
    benchmark::DoNotOptimize(&tracer);
  }
  state.SetLabel(WorkloadName(state) + " embree robust");
  state.counters["triangles"] = static_cast<double>(s.meshes[0].num_triangles());
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(s.meshes[0].num_triangles()));
}

// One primary ray per pixel centre; flat adds tessera's shading of the hits.
void BM_Embree_PrimaryRays(benchmark::State& state) {
  const scene::Scene& s = CachedScene(WorkloadName(state));
  ReferenceCoverage(WorkloadName(state));
  Stats stats;
  truth::Tracer tracer(s, Options(state, Engine::kReference), stats);
  const bool flat = state.range(2) != 0;
  const shade::ShadeOptions shade_options = FlatShading(state);
  VisibilityBuffer vb;
  for (auto _ : state) {
    tracer.Trace(SamplePattern::Center(), false, vb, stats);
    benchmark::DoNotOptimize(vb.depth.data());
    if (flat) {
      const Image image = shade::Shade(vb, s, shade_options);
      benchmark::DoNotOptimize(image.pixels.data());
    }
  }
  Finish(state, s, "embree rtcIntersect16 coherent robust", CountCovered(vb));
}

#if TESSERA_HAVE_LLVMPIPE
// Threads of this process (Linux /proc), so the table shows that
// LP_NUM_THREADS took effect: llvmpipe adds that many rasterizer threads.
double ProcessThreads() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "Threads:") {
      double n = 0;
      status >> n;
      return n;
    }
  }
  return 0;
}

// One llvmpipe context at a time (its thread count is fixed at creation);
// the arguments put threads outermost so that it is rebuilt only twice.
bench::LlvmpipeContext& Llvmpipe(int threads, const std::string& workload) {
  static std::unique_ptr<bench::LlvmpipeContext> context;
  static std::string uploaded;
  if (!context || context->threads() != threads) {
    context.reset();
    context = std::make_unique<bench::LlvmpipeContext>(kWidth, kHeight, threads);
    uploaded.clear();
  }
  if (uploaded != workload) {
    context->Upload(CachedScene(workload));
    uploaded = workload;
  }
  return *context;
}

void BM_Llvmpipe_Frame(benchmark::State& state) {
  const scene::Scene& s = CachedScene(WorkloadName(state));
  const std::int64_t reference = ReferenceCoverage(WorkloadName(state));
  bench::LlvmpipeContext& gl = Llvmpipe(static_cast<int>(state.range(1)), WorkloadName(state));
  const auto shading = state.range(2) != 0 ? bench::GlShading::kFlat
                                           : bench::GlShading::kDepthOnly;
  const bool cull_back = (WorkloadCull(WorkloadName(state)) & kCullBackface) != 0;
  gl.DrawFrame(shading, cull_back);  // warm-up: shader compilation happens on first use
  for (auto _ : state) gl.DrawFrame(shading, cull_back);
  state.counters["cull_backface"] = cull_back ? 1.0 : 0.0;
  const std::int64_t covered = gl.CountCoveredPixels();
  Finish(state, s, gl.renderer(), covered);
  state.counters["process_threads"] = ProcessThreads();
  // The peer must really draw the same picture: llvmpipe's fill rule and
  // tessera's agree on all but edge pixels, far below 2% of the silhouette.
  const double ratio = static_cast<double>(covered) / static_cast<double>(reference);
  if (std::abs(ratio - 1.0) > 0.02) {
    state.SkipWithError(("llvmpipe covers " + std::to_string(covered) +
                         " pixels, the reference " + std::to_string(reference)).c_str());
  }
}
#endif

using Family = benchmark::internal::Benchmark;

void Cases(Family* b, bool threaded, bool shaded) {
  b->ArgNames(kArgNames)->Unit(benchmark::kMillisecond)->UseRealTime();
  // The machine may be shared: the fastest repetition is kept too.
  bench::KeepFastest(b);
  for (int threads = 1; threads <= (threaded ? 2 : 1); ++threads) {
    for (int mesh = 0; mesh < kNumWorkloads; ++mesh) {
      for (int shade = 0; shade <= (shaded ? 1 : 0); ++shade) b->Args({mesh, threads, shade});
    }
  }
}

BENCHMARK(BM_Reference_Frame)->Apply([](Family* b) { Cases(b, false, true); });
BENCHMARK(BM_Tiled_Frame)->Apply([](Family* b) { Cases(b, true, true); });
BENCHMARK(BM_Embree_BvhBuild)->Apply([](Family* b) { Cases(b, true, false); });
BENCHMARK(BM_Embree_PrimaryRays)->Apply([](Family* b) { Cases(b, true, true); });
#if TESSERA_HAVE_LLVMPIPE
BENCHMARK(BM_Llvmpipe_Frame)->Apply([](Family* b) { Cases(b, true, true); });
#endif

}  // namespace

BENCHMARK_MAIN();
