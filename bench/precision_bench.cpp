// The two precision contracts against each other on the canonical workloads
// at 1920×1080, depth only, f32-reversed: the warm frame time of each, and
// each one's depth error against the exact plane in double (compare's exact
// geometry: the sample's view ray meets the triangle's plane) on every
// covered sample, in float spacings (ULP) of that depth, with the fast
// contract's derived bound at the same samples (docs/verification.md).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "api/api.h"
#include "compare/detail/classify.h"
#include "compare/detail/screen_triangle.h"
#include "detail/common.h"

namespace {

using namespace tessera;  // NOLINT: benchmark glue

constexpr int kWidth = 1920;
constexpr int kHeight = 1080;

double Quantile(std::vector<double>& v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// Error and bound per covered sample, in ULP of the exact depth there.
void ReportDepthError(benchmark::State& state, const scene::Scene& s,
                      const RenderOptions& options, const VisibilityBuffer& vis) {
  compare::detail::TriangleCache geometry(s, options.depth);
  std::vector<double> error_ulp, bound_ulp;
  double worst_ratio = 0.0;
  for (int y = 0; y < vis.height; ++y) {
    for (int x = 0; x < vis.width; ++x) {
      for (int k = 0; k < vis.pattern.count(); ++k) {
        const std::size_t i = vis.Index(x, y, k);
        if (vis.mesh_id[i] == kNoHit) continue;
        const auto& t = geometry.Get(vis.mesh_id[i], vis.prim_id[i]);
        const double d = geometry.WindowDepthAt(t, vis.SamplePosition(x, y, k));
        if (!std::isfinite(d)) continue;
        const double ulp = DepthResolution(options.depth, d);
        const double error = std::fabs(static_cast<double>(vis.depth[i]) - d);
        const double bound = options.precision == Precision::kFast
                                 ? compare::detail::FastDepthBound(t, d, options.subpixel_bits)
                                 : 0.5 * ulp;
        error_ulp.push_back(error / ulp);
        bound_ulp.push_back(bound / ulp);
        worst_ratio = std::max(worst_ratio, error / bound);
      }
    }
  }
  state.counters["samples_measured"] = static_cast<double>(error_ulp.size());
  state.counters["error_ulp_max"] = Quantile(error_ulp, 1.0);
  state.counters["error_ulp_p99"] = Quantile(error_ulp, 0.99);
  state.counters["bound_ulp_max"] = Quantile(bound_ulp, 1.0);
  state.counters["bound_ulp_p99"] = Quantile(bound_ulp, 0.99);
  // Above 1 the derivation is wrong (tests/raster/fast_contract_test.cpp
  // gates the same quantity).
  state.counters["error_over_bound_max"] = worst_ratio;
}

void BM_Precision(benchmark::State& state, const std::string& workload, Precision precision) {
  const scene::Scene& s = bench::CachedWorkload(workload, kWidth, kHeight);
  RenderOptions options;
  options.precision = precision;
  options.threads = bench::MaxThreads();
  options.cull = kCullFrustum | kCullSmall | (workload == "soup_1m" ? 0u : kCullBackface);
  const std::optional<api::Frame> frame = bench::RunFrames(state, api::Renderer(options), s);
  if (frame) ReportDepthError(state, s, options, frame->visibility);
}

void Register() {
  std::vector<std::string> workloads = {"sphere_1m", "soup_1m", "terrain_2m"};
  if (bench::RunMode() == bench::Mode::kQuick) workloads = {"sphere_1m"};
  for (const std::string& w : workloads) {
    for (Precision p : {Precision::kFast, Precision::kExact}) {
      const std::string name = "BM_Precision/" + w + "/" + std::string(ToString(p));
      auto* b = benchmark::RegisterBenchmark(name.c_str(), BM_Precision, w, p);
      b->Unit(benchmark::kMillisecond)->UseRealTime();
      bench::KeepFastest(b);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  return tessera::bench::Main(argc, argv, "precision_bench", Register);
}
