// The tiled engine's knobs at 1920×1080 on the canonical workloads, depth
// only: thread scaling over TESSERA_BENCH_THREADS (default 1,2) and the tile
// size sweep 16…128 px at the largest thread count. Per-stage times
// (raster.*_ms), triangles per fate and block counters come from the frame's
// Stats; label = the SIMD target that ran.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "api/api.h"
#include "detail/common.h"

namespace {

using namespace tessera;  // NOLINT: benchmark glue

constexpr int kWidth = 1920;
constexpr int kHeight = 1080;
const int kTileSizes[] = {16, 32, 64, 128};

void BM_Raster(benchmark::State& state, const std::string& workload, int threads, int tile_px) {
  const scene::Scene& s = bench::CachedWorkload(workload, kWidth, kHeight);
  RenderOptions options;
  options.threads = threads;
  options.tile_px = tile_px;
  options.cull = bench::CullSet();
  bench::RunFrames(state, api::Renderer(options), s);
}

void Add(const std::string& family, const std::string& workload, int threads, int tile_px) {
  const std::string name = "BM_" + family + "/" + workload + "/tile:" + std::to_string(tile_px) +
                           "/threads:" + std::to_string(threads);
  auto* b = benchmark::RegisterBenchmark(name.c_str(), BM_Raster, workload, threads, tile_px);
  b->Unit(benchmark::kMillisecond)->UseRealTime();
  bench::KeepFastest(b);
}

void Register() {
  std::vector<std::string> workloads = {"sphere_1m", "soup_1m", "terrain_2m", "terrain_8m"};
  if (bench::RunMode() == bench::Mode::kQuick) workloads = {"sphere_1m", "terrain_2m"};
  const int default_tile = RenderOptions{}.tile_px;
  for (const std::string& w : workloads) {
    for (const int t : bench::ThreadList()) Add("Scaling", w, t, default_tile);
  }
  for (const std::string& w : workloads) {
    for (const int tile : kTileSizes) Add("TileSize", w, bench::MaxThreads(), tile);
  }
}

}  // namespace

int main(int argc, char** argv) {
  return tessera::bench::Main(argc, argv, "raster_bench", Register);
}
