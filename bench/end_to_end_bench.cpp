// End-to-end frames of the foundation: the scalar reference rasterizer and
// Embree's primary rays on the same generated meshes, camera and samples, so
// their ratio is measured in one run. BVH build is reported on its own.
#include <benchmark/benchmark.h>

#include "api/api.h"
#include "truth/truth.h"

namespace {

using namespace tessera;

scene::Scene MakeScene(const std::string& workload, int width, int height) {
  scene::Scene s;
  s.width = width;
  s.height = height;
  if (workload.starts_with("terrain")) s.camera.eye = {0.0, 1.2, 2.2};
  s.meshes.push_back(scene::GenerateWorkload(workload));
  s.instances.push_back(scene::Instance{});
  return s;
}

const char* kWorkloads[] = {"sphere_100k", "soup_1m", "terrain_2m"};

void Label(benchmark::State& state, const scene::Scene& s, const Stats& stats) {
  const auto it = stats.info.find("isa");
  state.SetLabel(std::string(kWorkloads[state.range(0)]) + " isa=" +
                 (it == stats.info.end() ? "scalar" : it->second));
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(s.meshes[0].num_triangles()));
}

void BM_Reference_Frame(benchmark::State& state) {
  const scene::Scene s = MakeScene(kWorkloads[state.range(0)], 1920, 1080);
  const api::Renderer renderer{RenderOptions{}};
  Stats last;
  for (auto _ : state) {
    api::Frame frame = renderer.Render(s);
    benchmark::DoNotOptimize(frame.visibility.depth.data());
    last = frame.stats;
  }
  Label(state, s, last);
  state.counters["rasterized"] = static_cast<double>(last.counts["triangles.rasterized"]);
}

void BM_Embree_BvhBuild(benchmark::State& state) {
  const scene::Scene s = MakeScene(kWorkloads[state.range(0)], 1920, 1080);
  Stats stats;
  for (auto _ : state) {
    truth::Tracer tracer(s, RenderOptions{}, stats);
    benchmark::DoNotOptimize(&tracer);
  }
  Label(state, s, stats);
}

void BM_Embree_PrimaryRays(benchmark::State& state) {
  const scene::Scene s = MakeScene(kWorkloads[state.range(0)], 1920, 1080);
  Stats stats;
  truth::Tracer tracer(s, RenderOptions{}, stats);
  VisibilityBuffer vb;
  for (auto _ : state) {
    tracer.Trace(SamplePattern::Center(), false, vb, stats);
    benchmark::DoNotOptimize(vb.depth.data());
  }
  Label(state, s, stats);
}

BENCHMARK(BM_Reference_Frame)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Embree_BvhBuild)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Embree_PrimaryRays)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
