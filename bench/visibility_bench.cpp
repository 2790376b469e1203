// Growth of every visibility method with the triangle count (1k … 1M) on one
// scene family at 512×512, 1 thread: milliseconds per frame (wall time, and
// the process's CPU time cpu_ms, which other load does not inflate), the peak
// resident set the frame adds, and what the method did (pieces after cuts,
// splits, pair tests, BSP nodes, Warnock regions). tools/plot_growth.py fits
// the growth exponents into results/visibility.{png,md}. Label = SIMD target.
#include <benchmark/benchmark.h>

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "api/api.h"
#include "detail/common.h"

namespace {

using namespace tessera;  // NOLINT: benchmark glue

// 512×512 keeps the object-space methods' per-sample work (painting, Warnock's
// leaves) small next to their per-triangle work, which is what grows, and
// bounds the 1M painter and BSP frames; 1/8 of a 1920×1080 frame's samples.
constexpr int kSize = 512;
const std::int64_t kCounts[] = {1000, 10000, 100000, 1000000};

struct MethodCase {
  const char* name;
  Method method;
  Engine engine;
};
const MethodCase kMethods[] = {
    {"zbuffer", Method::kZBuffer, Engine::kTiled},
    {"zbuffer-reference", Method::kZBuffer, Engine::kReference},
    {"painter", Method::kPainter, Engine::kTiled},
    {"bsp", Method::kBsp, Engine::kTiled},
    {"warnock", Method::kWarnock, Engine::kTiled},
    {"hidden-line", Method::kHiddenLine, Engine::kTiled},
};

// The scene family: WORKLOADS.md's soup (n independent triangles, centres
// uniform in [-1,1]³, random orientation, seed 1) with each triangle scaled
// about its centroid by (10^6/n)^(1/3), so that edge = 0.02·(10^6/n)^(1/3)
// (0.2 at 1k, 0.02 = soup_1m at 1M). Two triangles of edge e interpenetrate
// with probability ∝ e³ / volume, so the expected interpenetrations per
// triangle, n·e³, are the same at every size: the pairwise overlap work the
// object-space methods must do grows with n, not with a changing scene.
// Depth complexity (n·e²) grows as n^(1/3): 1.4 → 14 at the image centre.
scene::Scene GrowthScene(std::int64_t n) {
  scene::Scene s;
  s.width = kSize;
  s.height = kSize;
  scene::Mesh mesh = scene::Generate({"soup", n, 1});
  const double scale = std::cbrt(1e6 / static_cast<double>(n));
  for (std::size_t t = 0; t < mesh.num_triangles(); ++t) {
    const std::uint32_t* v = &mesh.indices[3 * t];
    double c[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k) {
      c[0] += mesh.x[v[k]] / 3.0, c[1] += mesh.y[v[k]] / 3.0, c[2] += mesh.z[v[k]] / 3.0;
    }
    for (int k = 0; k < 3; ++k) {
      mesh.x[v[k]] = static_cast<float>(c[0] + (mesh.x[v[k]] - c[0]) * scale);
      mesh.y[v[k]] = static_cast<float>(c[1] + (mesh.y[v[k]] - c[1]) * scale);
      mesh.z[v[k]] = static_cast<float>(c[2] + (mesh.z[v[k]] - c[2]) * scale);
    }
  }
  s.meshes.push_back(std::move(mesh));
  s.instances.push_back(scene::Instance{});
  return s;
}

const scene::Scene& CachedGrowthScene(std::int64_t n) {
  static std::map<std::int64_t, std::unique_ptr<scene::Scene>> cache;
  auto& entry = cache[n];
  if (!entry) entry = std::make_unique<scene::Scene>(GrowthScene(n));
  return *entry;
}

// What one measured size cost, for predicting the next (a method's cases run
// in increasing size).
struct Measured {
  std::int64_t n = 0;
  double ms = 0, peak_bytes = 0, pair_tests = 0;  // ms: CPU time per frame
};
std::map<std::string, std::vector<Measured>>& History() {
  static std::map<std::string, std::vector<Measured>> history;
  return history;
}

// Limits per frame: time by run mode, memory 4 GB (a sixth of this shared
// 24 GB machine), and the painter's own 2^28 pair tests (painter.cpp).
double TimeBudgetMs() {
  switch (bench::RunMode()) {
    case bench::Mode::kQuick: return 20e3;
    case bench::Mode::kDefault: return 120e3;
    case bench::Mode::kFull: return 900e3;
  }
  return 120e3;
}
constexpr double kMemoryBudgetBytes = 4e9;
constexpr double kPainterPairTests = 268435456.0;  // 2^28

// Extrapolates value(n) from the last two measured sizes with the exponent
// between them, at least 1 (small sizes are dominated by per-frame constants
// such as the clear, which would understate the growth).
double Predict(const std::vector<Measured>& h, std::int64_t n, double Measured::*field,
               double* exponent) {
  const Measured& last = h.back();
  double k = 1.0;
  if (h.size() >= 2) {
    const Measured& prev = h[h.size() - 2];
    if (prev.*field > 0 && last.*field > 0) {
      k = std::log(last.*field / prev.*field) /
          std::log(static_cast<double>(last.n) / static_cast<double>(prev.n));
    }
  }
  k = std::max(k, 1.0);
  *exponent = k;
  return last.*field * std::pow(static_cast<double>(n) / static_cast<double>(last.n), k);
}

std::string Fixed(double x, int digits) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, x);
  return text;
}

// The reason to skip `method` at n, or "" to run it: a limit the prediction
// from the smaller sizes exceeds.
std::string SkipReason(const std::string& method, std::int64_t n) {
  const auto it = History().find(method);
  if (it == History().end() || it->second.empty()) return "";
  const std::vector<Measured>& h = it->second;
  const std::string from = " (extrapolated from " + std::to_string(h.back().n) +
                           " triangles, growth exponent ";
  double k = 1;
  const double ms = Predict(h, n, &Measured::ms, &k);
  if (ms > TimeBudgetMs()) {
    return "skipped: predicted " + Fixed(ms / 1e3, 0) + " CPU s per frame" + from + Fixed(k, 2) +
           ") exceeds this mode's budget of " + Fixed(TimeBudgetMs() / 1e3, 0) + " s";
  }
  const double bytes = Predict(h, n, &Measured::peak_bytes, &k);
  if (bytes > kMemoryBudgetBytes) {
    return "skipped: predicted peak " + Fixed(bytes / 1e9, 1) + " GB" + from + Fixed(k, 2) +
           ") exceeds the 4 GB budget";
  }
  if (method == "painter" && h.back().pair_tests > 0) {
    const double tests = Predict(h, n, &Measured::pair_tests, &k);
    if (tests > kPainterPairTests) {
      return "skipped: predicted " + Fixed(tests / 1e6, 0) + "M pair tests" + from +
             Fixed(k, 2) + ") exceed the painter's limit of 2^28 (it would stop with an Error)";
    }
  }
  return "";
}

// CPU time of the whole process in ms. Every case runs on 1 thread, so this
// is the frame's work, and unlike wall time it does not grow when other
// processes share the cores (this machine's load average is often above 2).
double ProcessCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

std::int64_t Count(const Stats& stats, const std::string& key) {
  const auto it = stats.counts.find(key);
  return it == stats.counts.end() ? 0 : it->second;
}

// The method's own counters (painter.*, bsp.*, warnock.*, hidden_line.*) of
// the last frame (every frame of a case is the same), plus the names shared
// across methods that tools/plot_growth.py tabulates.
void ReportMethodCounters(benchmark::State& state, const Stats& stats) {
  for (const auto& [key, count] : stats.counts) {
    for (const char* prefix : {"painter.", "bsp.", "warnock.", "hidden_line."}) {
      if (key.starts_with(prefix)) {
        std::string name = key;
        std::replace(name.begin(), name.end(), '.', '_');
        state.counters[name] = static_cast<double>(count);
      }
    }
  }
  // Pieces: painter fragments, BSP pieces, or hidden-line edge pieces (visible
  // and hidden); pair tests: the painter's overlap tests or hidden-line's
  // edge-against-triangle tests.
  const std::int64_t pieces = Count(stats, "painter.fragments") + Count(stats, "bsp.pieces") +
                              Count(stats, "hidden_line.pieces.visible") +
                              Count(stats, "hidden_line.pieces.hidden");
  if (pieces > 0) state.counters["pieces"] = static_cast<double>(pieces);
  state.counters["splits"] =
      static_cast<double>(Count(stats, "painter.splits") + Count(stats, "bsp.splits"));
  state.counters["pair_tests"] =
      static_cast<double>(Count(stats, "painter.tests") + Count(stats, "hidden_line.tests"));
}

void BM_Visibility(benchmark::State& state, const MethodCase& m, std::int64_t n) {
  const std::string skip = SkipReason(m.name, n);
  if (!skip.empty()) {
    state.SkipWithError(skip.c_str());
    return;
  }
  const scene::Scene& s = CachedGrowthScene(n);
  RenderOptions options;
  options.method = m.method;
  options.engine = m.engine;
  options.threads = 1;
  const bool peak_known = bench::ResetPeakRss();
  const double rss_before = bench::CurrentRssBytes();
  const double cpu_before = ProcessCpuMs();
  const std::optional<api::Frame> frame = bench::RunFrames(state, api::Renderer(options), s);
  if (!frame) return;
  const double cpu_ms = (ProcessCpuMs() - cpu_before) / static_cast<double>(state.iterations());
  const double peak = peak_known ? bench::PeakRssBytes() - rss_before : -1.0;
  state.counters["cpu_ms"] = cpu_ms;
  state.counters["peak_bytes"] = peak;
  ReportMethodCounters(state, frame->stats);
  const auto isa = frame->stats.info.find("isa");
  if (isa == frame->stats.info.end()) state.SetLabel("scalar");
  const Measured measured{n, cpu_ms, std::max(peak, 0.0), state.counters["pair_tests"]};
  std::vector<Measured>& h = History()[m.name];
  // Repetitions of one size keep its fastest run (contention only adds time).
  if (!h.empty() && h.back().n == n) {
    if (measured.ms < h.back().ms) h.back() = measured;
  } else {
    h.push_back(measured);
  }
}

// Method-major, sizes increasing: each method's smaller sizes run first, so
// that SkipReason can extrapolate from them. Quick mode stops at 100k.
void Register() {
  for (const MethodCase& m : kMethods) {
    for (const std::int64_t n : kCounts) {
      if (bench::RunMode() == bench::Mode::kQuick && n > 100000) continue;
      const std::string name = std::string("BM_Visibility/") + m.name +
                               "/triangles:" + std::to_string(n) + "/threads:1";
      auto* b = benchmark::RegisterBenchmark(name.c_str(), BM_Visibility, m, n);
      b->Unit(benchmark::kMillisecond)->UseRealTime();
      // One frame of a large case takes seconds: one iteration is enough.
      if (n >= 100000) b->Iterations(1);
      bench::KeepFastest(b);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  return tessera::bench::Main(argc, argv, "visibility_bench", Register);
}
