// Raster frames at 1920x1080 on the canonical workloads (WORKLOADS.md):
// the tiled engine (1 and 2 threads, best SIMD target) against the scalar
// reference, items = input triangles, label = the SIMD target that ran.
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "core/core.h"
#include "raster/raster.h"
#include "scene/scene.h"

namespace {

using namespace tessera;  // NOLINT: benchmark glue

const std::vector<std::string> kWorkloads = {"sphere_1m", "soup_1m", "terrain_2m"};

// The workload's mesh with its canonical camera (generated outside the timing).
scene::Scene Workload(int index) {
  scene::Scene s;
  s.meshes.push_back(scene::GenerateWorkload(kWorkloads[index]));
  s.instances.push_back(scene::Instance{});
  if (kWorkloads[index].rfind("terrain", 0) == 0) s.camera.eye = glm::dvec3(0.0, 1.2, 2.2);
  return s;
}

void Run(benchmark::State& state, Engine engine) {
  const scene::Scene s = Workload(static_cast<int>(state.range(0)));
  RenderOptions options;
  options.engine = engine;
  options.threads = static_cast<int>(state.range(1));
  VisibilityBuffer vis;
  Stats stats;
  for (auto _ : state) {
    stats = Stats{};
    if (engine == Engine::kTiled) {
      raster::RasterizeTiled(s, options, SamplePattern::Center(), vis, stats);
    } else {
      raster::RasterizeReference(s, options, SamplePattern::Center(), vis, stats);
    }
    benchmark::DoNotOptimize(vis.depth.data());
  }
  const std::int64_t triangles = stats.counts["triangles.input"];
  state.SetItemsProcessed(state.iterations() * triangles);
  state.SetLabel(kWorkloads[state.range(0)] + " " + stats.info["isa"]);
  state.counters["rasterized"] = static_cast<double>(stats.counts["triangles.rasterized"]);
  state.counters["culled_backface"] =
      static_cast<double>(stats.counts["triangles.culled.backface"]);
  state.counters["samples_written"] = static_cast<double>(stats.counts["samples.written"]);
  for (const char* key : {"raster.vertex", "raster.setup", "raster.bin", "raster.tiles"}) {
    if (stats.timings_ms.count(key)) {
      state.counters[std::string(key) + "_ms"] = stats.timings_ms[key];
    }
  }
}

void BM_Tiled_Frame(benchmark::State& state) { Run(state, Engine::kTiled); }
void BM_Reference_Frame(benchmark::State& state) { Run(state, Engine::kReference); }

BENCHMARK(BM_Tiled_Frame)
    ->ArgsProduct({{0, 1, 2}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Reference_Frame)
    ->ArgsProduct({{0, 1, 2}, {1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
