// Shared benchmark glue: run mode and thread list from the environment,
// workload cache, nominal CPU frequency, Stats → counters, the frame loop,
// peak-RSS probes and main().
#include "detail/common.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace tessera::bench {

Mode RunMode() {
  const char* mode = std::getenv("TESSERA_BENCH_MODE");
  const std::string text = mode ? mode : "default";
  if (text == "quick") return Mode::kQuick;
  if (text == "full") return Mode::kFull;
  if (text == "default") return Mode::kDefault;
  Fail("TESSERA_BENCH_MODE", "'" + text + "' is not quick, default or full");
}

std::vector<int> ThreadList() {
  const char* env = std::getenv("TESSERA_BENCH_THREADS");
  const std::string text = env && *env ? env : "1,2";
  std::vector<int> threads;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    char* end = nullptr;
    const long n = std::strtol(item.c_str(), &end, 10);
    // 1024 workers is far beyond any machine this runs on; it bounds typos.
    if (item.empty() || *end != '\0' || n < 1 || n > 1024) {
      Fail("TESSERA_BENCH_THREADS",
           "'" + text + "' is not a comma-separated list of thread counts 1..1024");
    }
    if (std::find(threads.begin(), threads.end(), n) == threads.end()) {
      threads.push_back(static_cast<int>(n));
    }
  }
  std::sort(threads.begin(), threads.end());
  return threads;
}

std::uint32_t CullSet() {
  const char* env = std::getenv("TESSERA_BENCH_CULL");
  if (!env || !*env) return RenderOptions{}.cull;
  const std::optional<std::uint32_t> cull = ParseCull(env);
  if (!cull) {
    Fail("TESSERA_BENCH_CULL", std::string("'") + env +
                                   "' is not none or a comma-separated set of "
                                   "frustum,backface,small,occlusion");
  }
  return *cull;
}

int MaxThreads() { return ThreadList().back(); }

const scene::Scene& CachedWorkload(const std::string& name, int width, int height) {
  static std::map<std::string, std::unique_ptr<scene::Scene>> cache;
  auto& entry = cache[name + "@" + std::to_string(width) + "x" + std::to_string(height)];
  if (!entry) {
    entry = std::make_unique<scene::Scene>();
    entry->width = width;
    entry->height = height;
    if (name.starts_with("terrain")) entry->camera.eye = {0.0, 1.2, 2.2};
    entry->meshes.push_back(scene::GenerateWorkload(name));
    entry->instances.push_back(scene::Instance{});
  }
  return *entry;
}

namespace {

double CpuinfoMhz() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line)) {
    if (line.rfind("cpu MHz", 0) != 0) continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos) return 0.0;
    return std::strtod(line.c_str() + colon + 1, nullptr);
  }
  return 0.0;
}

// A chain of 2^28 dependent adds: each needs the previous result, so the loop
// runs at one add per cycle (latency 1) whatever the issue width; the asm
// barrier keeps the compiler from folding the chain into a multiply.
double CalibratedMhz() {
  constexpr std::int64_t kAdds = std::int64_t{1} << 28;
  std::uint64_t x = 1;
  const auto start = std::chrono::steady_clock::now();
  for (std::int64_t i = 0; i < kAdds; ++i) {
    x += 1;
    asm volatile("" : "+r"(x));
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  benchmark::DoNotOptimize(x);
  return static_cast<double>(kAdds) / seconds / 1e6;
}

}  // namespace

double NominalMhz(bool* calibrated) {
  static const double cpuinfo = CpuinfoMhz();
  if (cpuinfo > 0.0) {
    if (calibrated) *calibrated = false;
    return cpuinfo;
  }
  static const double measured = CalibratedMhz();
  if (calibrated) *calibrated = true;
  return measured;
}

std::int64_t MeshBytes(const scene::Scene& scene) {
  std::int64_t bytes = 0;
  for (const scene::Instance& instance : scene.instances) {
    const scene::Mesh& mesh = scene.meshes.at(instance.mesh);
    bytes += static_cast<std::int64_t>(mesh.num_vertices() * 3 * sizeof(float) +
                                       mesh.indices.size() * sizeof(std::uint32_t));
  }
  return bytes;
}

void StatsMean::Add(const Stats& stats) {
  total_.Merge(stats);
  ++frames_;
}

namespace {

std::string CounterName(std::string key) {
  std::replace(key.begin(), key.end(), '.', '_');
  return key;
}

}  // namespace

void StatsMean::Report(benchmark::State& state) const {
  if (frames_ == 0) return;
  const double n = static_cast<double>(frames_);
  for (const auto& [key, ms] : total_.timings_ms) state.counters[CounterName(key) + "_ms"] = ms / n;
  const std::string culled = "triangles.culled.";
  for (const auto& [key, count] : total_.counts) {
    std::string name;
    if (key.rfind(culled, 0) == 0) {
      name = "culled_" + key.substr(culled.size());
    } else if (key.rfind("triangles.", 0) == 0) {
      name = key.substr(std::string("triangles.").size());
    } else if (key.rfind("blocks.", 0) == 0 || key == "samples.written") {
      name = CounterName(key);
    } else {
      continue;
    }
    state.counters[name] = static_cast<double>(count) / n;
  }
}

double Fastest(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

void KeepFastest(benchmark::internal::Benchmark* b) { b->ComputeStatistics("min", Fastest); }

std::optional<api::Frame> RunFrames(benchmark::State& state, const api::Renderer& renderer,
                                    const scene::Scene& scene, const AfterFrame& after) {
  StatsMean mean;
  api::Frame frame;
  for (auto _ : state) {
    try {
      renderer.Render(scene, frame);  // the previous frame's buffers, as an application would
      if (after) after(frame);
    } catch (const Error& e) {
      state.SkipWithError(e.what());
      return std::nullopt;
    }
    benchmark::DoNotOptimize(frame.visibility.depth.data());
    mean.Add(frame.stats);
  }
  mean.Report(state);
  const auto triangles = static_cast<std::int64_t>(scene.meshes.at(0).num_triangles());
  state.SetItemsProcessed(state.iterations() * triangles);
  state.counters["triangles"] = static_cast<double>(triangles);
  state.counters["threads_used"] = static_cast<double>(frame.stats.counts["threads"]);
  const auto isa = frame.stats.info.find("isa");
  state.SetLabel(isa == frame.stats.info.end() ? "?" : isa->second);
  return frame;
}

namespace {

// A "Key:   1234 kB" line of a /proc file (/proc/self/status,
// /proc/meminfo) in bytes, -1 when absent.
double ProcBytes(const char* path, const std::string& wanted) {
  std::ifstream file(path);
  std::string key;
  while (file >> key) {
    if (key == wanted) {
      double kb = 0;
      file >> kb;
      return kb * 1024.0;
    }
  }
  return -1.0;
}

}  // namespace

bool ResetPeakRss() {
#if defined(__GLIBC__)
  // Memory freed by earlier cases stays resident in glibc's arenas and would
  // be reused unseen; returning it to the system first makes the peak count it.
  malloc_trim(0);
#endif
  std::ofstream clear_refs("/proc/self/clear_refs");
  clear_refs << "5";
  clear_refs.flush();
  return static_cast<bool>(clear_refs);
}

double PeakRssBytes() { return ProcBytes("/proc/self/status", "VmHWM:"); }
double CurrentRssBytes() { return ProcBytes("/proc/self/status", "VmRSS:"); }
double AvailableMemoryBytes() { return ProcBytes("/proc/meminfo", "MemAvailable:"); }

int Main(int argc, char** argv, const char* binary, const std::function<void()>& add) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  try {
    CullSet();  // a malformed TESSERA_BENCH_CULL fails here, before any case runs
    add();
  } catch (const Error& e) {
    std::fprintf(stderr, "%s: %s\n", binary, e.what());
    return 1;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

}  // namespace tessera::bench
