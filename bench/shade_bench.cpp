// The shade stage alone at 1920×1080, flat shading: the A-buffer resolve
// (ResolveFragments) of 16-sample glass and sphere_1m frames against its
// plain oracle (detail::ResolveFragmentsReference), and Shade of the 1-sample
// z-buffer frame of sphere_1m (the baseline of the A-buffer's cost target),
// each on 1 and 2 threads. The frame is rendered once, outside the timing.
// Counters: fragments and pixels of the frame, ns per fragment of CPU time
// over every thread (process CPU time, which other load does not inflate as
// it does wall time); the Time column is wall time.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <string>

#include "api/api.h"
#include "detail/common.h"
#include "shade/detail/resolve.h"
#include "shade/shade.h"

namespace {

using namespace tessera;  // NOLINT: benchmark glue

constexpr int kWidth = 1920;
constexpr int kHeight = 1080;

// WORKLOADS.md's glass as abuffer_bench builds it: sphere_100k inside three
// nested shells of alpha 0.3.
const scene::Scene& Glass() {
  static const std::unique_ptr<scene::Scene> glass = [] {
    auto s = std::make_unique<scene::Scene>();
    s->width = kWidth;
    s->height = kHeight;
    s->meshes.push_back(scene::GenerateWorkload("sphere_100k"));
    for (double scale : {1.0, 1.2, 1.4, 1.6}) {
      scene::Instance instance;
      instance.model = glm::dmat4(scale);
      instance.model[3][3] = 1.0;
      instance.material.color = scale == 1.0 ? glm::vec3(0.9f, 0.6f, 0.3f)
                                             : glm::vec3(0.5f, 0.7f, 0.9f);
      instance.material.opacity = scale == 1.0 ? 1.0f : 0.3f;
      s->instances.push_back(instance);
    }
    return s;
  }();
  return *glass;
}

const scene::Scene& Workload(const std::string& name) {
  return name == "glass" ? Glass() : bench::CachedWorkload(name, kWidth, kHeight);
}

// The frame of `name` rendered once per process and method.
const api::Frame& CachedFrame(const std::string& name, Method method, int samples) {
  static std::map<std::string, std::unique_ptr<api::Frame>> cache;
  auto& entry = cache[name + "/" + std::string(ToString(method)) + "/" + std::to_string(samples)];
  if (!entry) {
    RenderOptions options;
    options.method = method;
    options.samples = samples;
    entry = std::make_unique<api::Frame>(api::Renderer(options).Render(Workload(name)));
  }
  return *entry;
}

enum class Kind { kResolve, kResolveReference, kShade };

void BM_Shade(benchmark::State& state, Kind kind, const std::string& name, int threads) {
  const scene::Scene& s = Workload(name);
  const Method method = kind == Kind::kShade ? Method::kZBuffer : Method::kABuffer;
  const api::Frame& frame = CachedFrame(name, method, kind == Kind::kShade ? 1 : 16);
  const shade::ShadeOptions options{shade::Shading::kFlat, {}, threads};
  for (auto _ : state) {
    Image image;
    switch (kind) {
      case Kind::kResolve: image = shade::ResolveFragments(*frame.fragments, s, options); break;
      case Kind::kResolveReference:
        image = shade::detail::ResolveFragmentsReference(*frame.fragments, s, options);
        break;
      case Kind::kShade: image = shade::Shade(frame.visibility, s, options); break;
    }
    benchmark::DoNotOptimize(image.pixels.data());
  }
  const double n = static_cast<double>(state.iterations());
  const double pixels = static_cast<double>(s.width) * s.height;
  const double items = frame.fragments ? static_cast<double>(frame.fragments->fragments.size())
                                       : pixels;
  state.counters["fragments"] = frame.fragments ? items : 0.0;
  state.counters["pixels"] = pixels;
  // CPU time of every thread per item: a per-core rate.
  state.counters["cpu_ns_per_item"] =
      benchmark::Counter(n * items * 1e-9, benchmark::Counter::kIsRate |
                                               benchmark::Counter::kInvert);
  state.SetItemsProcessed(static_cast<std::int64_t>(n * items));
}

void Register() {
  struct Case {
    const char* family;
    Kind kind;
    const char* workload;
  };
  const Case cases[] = {
      {"Resolve", Kind::kResolve, "sphere_1m"},
      {"Resolve", Kind::kResolve, "glass"},
      {"ResolveReference", Kind::kResolveReference, "sphere_1m"},
      {"ResolveReference", Kind::kResolveReference, "glass"},
      {"Shade", Kind::kShade, "sphere_1m"},
  };
  for (const Case& c : cases) {
    for (int threads : bench::ThreadList()) {
      const std::string samples = c.kind == Kind::kShade ? "1" : "16";
      const std::string name = std::string("BM_") + c.family + "/" + c.workload +
                               "/samples:" + samples + "/threads:" + std::to_string(threads);
      benchmark::RegisterBenchmark(name.c_str(), BM_Shade, c.kind, c.workload, threads)
          ->Unit(benchmark::kMillisecond)
          ->MeasureProcessCPUTime();  // rates per CPU second of all threads
    }
  }
}

}  // namespace

int main(int argc, char** argv) { return tessera::bench::Main(argc, argv, "shade_bench", Register); }
