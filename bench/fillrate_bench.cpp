// The fill-rate protocol of Masked Software Occlusion Culling (Hasselgren,
// Andersson, Akenine-Möller, HPG 2016), for comparability with its figures:
// a 1024×1024 target, random right triangles of leg 10…500 px parallel to the
// screen, drawn front-to-back and back-to-front, depth only; and micro
// triangles of leg 1, 2 and 4 px in index order (the engine's small-triangle
// rate, triangles per second per core). Counters give the
// per-frame triangles and nominal pixels; tools/bench_table.py turns them into
// MTris/s, GPixels/s and cycles per pixel (nominal clock, counter cpu_mhz).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "api/api.h"
#include "detail/common.h"

namespace {

using namespace tessera;  // NOLINT: benchmark glue

constexpr int kSize = 1024;
const int kLegs[] = {10, 25, 50, 75, 100, 250, 500};
// Micro triangles (the engine's small-triangle target: legs of 1, 2 and 4
// px submitted in index order, their depths as generated, not sorted).
const int kMicroLegs[] = {1, 2, 4};

// How a frame's triangles are ordered by depth.
enum class Order { kFrontToBack, kBackToFront, kIndex };

// Total triangle area of a frame, the same for every leg so that small and
// large triangles are compared at equal fill work (the paper also lowers the
// count as the leg grows). Full: 4M triangles at 10 px, 4·2^20·50 px ≈ 200
// screens of 1024²; default 1/16 (1M triangles at 10 px, 12.5 screens),
// quick 1/256.
double TotalArea() {
  const double full = 4.0 * 1024 * 1024 * 10 * 10 / 2;
  switch (bench::RunMode()) {
    case bench::Mode::kQuick: return full / 256;
    case bench::Mode::kDefault: return full / 16;
    case bench::Mode::kFull: return full;
  }
  return full;
}

// Triangles of one frame: the area budget over leg²/2, at least 64 (so that
// both threads of a 2-core machine get work at the 500 px leg) and at most
// the 10 px leg's count (the micro legs would otherwise need 26M triangles
// at 1 px by default).
std::int64_t TriangleCount(int leg) {
  const double count = TotalArea() / (0.5 * std::max(leg, 10) * std::max(leg, 10));
  return std::max<std::int64_t>(64, std::llround(count));
}

// Uniform double in [0, 1) from the top 53 bits: the same on every standard
// library, unlike std::uniform_real_distribution.
double Unit(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Camera at the origin looking down -z with a 90° field of view and aspect 1,
// so that a point at distance d and pixel (px, py) is at
// (d·(2px/W - 1), d·(1 - 2py/H), -d): every triangle lies in a plane of
// constant depth and projects to exactly the chosen pixel positions.
scene::Scene FillScene(int leg, Order order) {
  scene::Scene s;
  s.width = kSize;
  s.height = kSize;
  s.camera.eye = {0.0, 0.0, 0.0};
  s.camera.target = {0.0, 0.0, -1.0};
  s.camera.fov_y_deg = 90.0;
  s.camera.near = 0.5;
  s.camera.far = 100.0;
  const std::int64_t count = TriangleCount(leg);
  std::mt19937_64 rng(20160625u + static_cast<std::uint64_t>(leg));
  std::vector<double> depth(static_cast<std::size_t>(count));
  for (double& d : depth) d = 1.0 + 49.0 * Unit(rng);
  if (order == Order::kFrontToBack) std::sort(depth.begin(), depth.end());
  if (order == Order::kBackToFront) std::sort(depth.begin(), depth.end(), std::greater<>());
  scene::Mesh mesh;
  mesh.x.reserve(depth.size() * 3);
  mesh.y.reserve(depth.size() * 3);
  mesh.z.reserve(depth.size() * 3);
  mesh.indices.reserve(depth.size() * 3);
  const double span = kSize - leg;
  for (const double d : depth) {
    // The right angle sits at one of the four corners of a leg × leg box.
    const double x0 = span * Unit(rng), y0 = span * Unit(rng);
    const int corner = static_cast<int>(rng() & 3);
    const double cx = (corner & 1) ? x0 + leg : x0, cy = (corner & 2) ? y0 + leg : y0;
    const double ox = (corner & 1) ? x0 : x0 + leg, oy = (corner & 2) ? y0 : y0 + leg;
    double px[3] = {cx, ox, cx}, py[3] = {cy, cy, oy};
    // Counter-clockwise in NDC (y up) is clockwise on screen (y down).
    const double screen_area =
        (px[1] - px[0]) * (py[2] - py[0]) - (px[2] - px[0]) * (py[1] - py[0]);
    if (screen_area > 0) std::swap(px[1], px[2]), std::swap(py[1], py[2]);
    for (int k = 0; k < 3; ++k) {
      mesh.indices.push_back(static_cast<std::uint32_t>(mesh.x.size()));
      mesh.x.push_back(static_cast<float>(d * (2.0 * px[k] / kSize - 1.0)));
      mesh.y.push_back(static_cast<float>(d * (1.0 - 2.0 * py[k] / kSize)));
      mesh.z.push_back(static_cast<float>(-d));
    }
  }
  s.meshes.push_back(std::move(mesh));
  s.instances.push_back(scene::Instance{});
  return s;
}

// One scene at a time: the 10 px one holds 4M triangles (~190 MB) in --full,
// and the cases run leg by leg, so at most a few regenerations happen.
const scene::Scene& CachedFillScene(int leg, Order order) {
  static scene::Scene cached;
  static int cached_key = -1;
  const int key = leg * 3 + static_cast<int>(order);
  if (key != cached_key) {
    cached = FillScene(leg, order);
    cached_key = key;
  }
  return cached;
}

void BM_Fillrate(benchmark::State& state, int leg, Order order, int threads) {
  const scene::Scene& s = CachedFillScene(leg, order);
  RenderOptions options;
  options.threads = threads;
  const std::optional<api::Frame> frame = bench::RunFrames(state, api::Renderer(options), s);
  if (!frame) return;
  const auto triangles = static_cast<std::int64_t>(s.meshes[0].num_triangles());
  state.counters["pixels"] = static_cast<double>(triangles) * 0.5 * leg * leg;
  bool calibrated = false;
  state.counters["cpu_mhz"] = bench::NominalMhz(&calibrated);
  state.counters["mhz_calibrated"] = calibrated ? 1.0 : 0.0;
}

void RegisterCase(int leg, Order order, int threads) {
  const char* names[] = {"/front_to_back", "/back_to_front", "/index_order"};
  const std::string name = std::string("BM_Fillrate/leg:") + std::to_string(leg) +
                           names[static_cast<int>(order)] + "/threads:" + std::to_string(threads);
  auto* b = benchmark::RegisterBenchmark(name.c_str(), BM_Fillrate, leg, order, threads);
  b->Unit(benchmark::kMillisecond)->UseRealTime();
  bench::KeepFastest(b);
}

void Register() {
  for (const int leg : kMicroLegs) {
    for (const int threads : bench::ThreadList()) RegisterCase(leg, Order::kIndex, threads);
  }
  for (const int leg : kLegs) {
    for (const Order order : {Order::kFrontToBack, Order::kBackToFront}) {
      for (const int threads : bench::ThreadList()) RegisterCase(leg, order, threads);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  return tessera::bench::Main(argc, argv, "fillrate_bench", Register);
}
