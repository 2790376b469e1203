// The benchmark matrix: {cull sets} × {shading modes} × {depth formats} ×
// {canonical workloads} at 1920×1080, end to end through api::Renderer and
// shade::Shade. Each case reports per-stage times (raster.*_ms from the
// frame's Stats, shade_ms), triangles per fate (culled_<reason>, rasterized)
// and Mtri/s (items = input triangles). TESSERA_BENCH_MODE full runs the whole
// product at every thread count; default and quick run a subset (Register).
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "api/api.h"
#include "detail/common.h"
#include "shade/shade.h"

namespace {

using namespace tessera;  // NOLINT: benchmark glue

constexpr int kWidth = 1920;
constexpr int kHeight = 1080;

// Cull sets in the order each adds one reason to the previous.
const char* const kCullSets[] = {"none", "frustum", "frustum,backface",
                                 "frustum,backface,small",
                                 "frustum,backface,small,occlusion"};
const shade::Shading kShadings[] = {shade::Shading::kNone, shade::Shading::kAmbient,
                                    shade::Shading::kFlat, shade::Shading::kGouraud,
                                    shade::Shading::kPhong};
const DepthFormat kDepths[] = {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU24,
                               DepthFormat::kU16};
const char* const kWorkloads[] = {"sphere_1m", "soup_1m", "terrain_2m", "terrain_8m"};

struct Case {
  std::string workload;
  std::string cull;
  shade::Shading shading = shade::Shading::kNone;
  DepthFormat depth = DepthFormat::kF32Reversed;
  int threads = 1;
};

// "none" shading measures visibility alone: no shade pass runs (shade::Shade
// with kNone would paint false colours per mesh id, a cost no mode needs).
void BM_Matrix(benchmark::State& state, const Case& c) {
  const scene::Scene& s = bench::CachedWorkload(c.workload, kWidth, kHeight);
  RenderOptions options;
  options.cull = *ParseCull(c.cull);
  options.depth = c.depth;
  options.threads = c.threads;
  shade::ShadeOptions shading;
  shading.shading = c.shading;
  shading.threads = c.threads;
  bench::AfterFrame shade_frame;
  if (c.shading != shade::Shading::kNone) {
    shade_frame = [&](api::Frame& frame) {
      ScopedTimer timer(frame.stats, "shade");
      const Image image = shade::Shade(frame.visibility, s, shading);
      benchmark::DoNotOptimize(image.pixels.data());
    };
  }
  bench::RunFrames(state, api::Renderer(options), s, shade_frame);
}

void Add(const Case& c) {
  std::string cull = c.cull;
  for (char& ch : cull) ch = ch == ',' ? '+' : ch;
  const std::string name = "BM_Matrix/" + c.workload + "/cull:" + cull + "/shading:" +
                           std::string(shade::ToString(c.shading)) + "/depth:" +
                           std::string(ToString(c.depth)) + "/threads:" +
                           std::to_string(c.threads);
  auto* b = benchmark::RegisterBenchmark(name.c_str(), BM_Matrix, c);
  b->Unit(benchmark::kMillisecond)->UseRealTime();
  bench::KeepFastest(b);
}

// Full: the whole product at every thread count. Default: at the largest
// thread count, every cull set on every workload (no shading, f32-reversed),
// then every shading mode and every depth format (cull frustum) on sphere_1m
// and terrain_2m. Quick: the default's cases on sphere_1m only.
void Register() {
  const bench::Mode mode = bench::RunMode();
  if (mode == bench::Mode::kFull) {
    for (const char* w : kWorkloads) {
      for (const char* cull : kCullSets) {
        for (const shade::Shading sh : kShadings) {
          for (const DepthFormat d : kDepths) {
            for (const int t : bench::ThreadList()) Add({w, cull, sh, d, t});
          }
        }
      }
    }
    return;
  }
  const int t = bench::MaxThreads();
  std::vector<std::string> all(std::begin(kWorkloads), std::end(kWorkloads));
  std::vector<std::string> some = {"sphere_1m", "terrain_2m"};
  if (mode == bench::Mode::kQuick) all = some = {"sphere_1m"};
  for (const std::string& w : all) {
    for (const char* cull : kCullSets) Add({w, cull, shade::Shading::kNone, kDepths[0], t});
  }
  for (const std::string& w : some) {
    for (const shade::Shading sh : kShadings) {
      if (sh != shade::Shading::kNone) Add({w, "frustum", sh, kDepths[0], t});
    }
    for (const DepthFormat d : kDepths) {
      if (d != kDepths[0]) Add({w, "frustum", shade::Shading::kNone, d, t});
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  return tessera::bench::Main(argc, argv, "matrix_bench", Register);
}
