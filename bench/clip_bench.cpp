// Clipping benchmarks: the three segment clippers on one seeded random segment set
// (segments/s, with trivial accept/reject rates and intersections per segment as
// counters), Sutherland-Hodgman and Weiler-Atherton in polygons/s.
#include <cmath>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "geometry/clip2d.h"

namespace {

namespace geo = tessera::geometry;

double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * double(rng() >> 11) * 0x1.0p-53;
}

// Segments in [-2, 2]^2 against the window [-1, 1]^2; range(0) sets the length scale
// (percent of the box), which moves the mix between trivial and clipped cases.
std::vector<glm::dvec2> Segments(double length) {
  std::mt19937_64 rng(5);
  std::vector<glm::dvec2> pts;
  for (int i = 0; i < 4096; ++i) {
    const glm::dvec2 a(Uniform(rng, -2, 2), Uniform(rng, -2, 2));
    const glm::dvec2 d(Uniform(rng, -length, length), Uniform(rng, -length, length));
    pts.push_back(a);
    pts.push_back(a + d);
  }
  return pts;
}

using Clipper = geo::SegmentClip (*)(glm::dvec2, glm::dvec2, const geo::Window&,
                                     geo::SegmentStats*);

void RunSegments(benchmark::State& state, Clipper clip) {
  const std::vector<glm::dvec2> pts = Segments(4.0 * double(state.range(0)) / 100.0);
  const geo::Window w{-1, -1, 1, 1};
  geo::SegmentStats stats;
  for (auto _ : state) {
    for (std::size_t i = 0; i < pts.size(); i += 2) {
      geo::SegmentClip r = clip(pts[i], pts[i + 1], w, &stats);
      benchmark::DoNotOptimize(r);
    }
  }
  const double n = double(state.iterations()) * double(pts.size() / 2);
  state.SetItemsProcessed(std::int64_t(n));
  state.SetLabel("scalar");
  state.counters["trivial_accept"] = double(stats.trivial_accept) / n;
  state.counters["trivial_reject"] = double(stats.trivial_reject) / n;
  state.counters["intersections"] = double(stats.intersections) / n;
}

void BM_Segment_CohenSutherland(benchmark::State& s) { RunSegments(s, geo::ClipCohenSutherland); }
void BM_Segment_LiangBarsky(benchmark::State& s) { RunSegments(s, geo::ClipLiangBarsky); }
void BM_Segment_NichollLeeNicholl(benchmark::State& s) {
  RunSegments(s, geo::ClipNichollLeeNicholl);
}
BENCHMARK(BM_Segment_CohenSutherland)->Arg(10)->Arg(50)->Arg(100);
BENCHMARK(BM_Segment_LiangBarsky)->Arg(10)->Arg(50)->Arg(100);
BENCHMARK(BM_Segment_NichollLeeNicholl)->Arg(10)->Arg(50)->Arg(100);

// A star-shaped (concave) ring of `count` lattice vertices around `centre`.
geo::Polygon::value_type Star(std::mt19937_64& rng, glm::dvec2 centre, int count) {
  geo::Polygon::value_type ring;
  for (int i = 0; i < count; ++i) {
    const double t = 2.0 * M_PI * (i + 0.5 * Uniform(rng, 0, 1)) / count;
    const double r = Uniform(rng, 0.5, 1.0) * 1e6;
    ring.push_back({std::llround(centre.x + r * std::cos(t)),
                    std::llround(centre.y + r * std::sin(t))});
  }
  return ring;
}

geo::Ring Real(const geo::Polygon::value_type& ring) {
  geo::Ring out;
  for (glm::i64vec2 v : ring) out.push_back(glm::dvec2(v));
  return out;
}

void BM_SutherlandHodgman(benchmark::State& state) {
  std::mt19937_64 rng(6);
  std::vector<geo::Ring> subjects;
  for (int i = 0; i < 64; ++i) subjects.push_back(Real(Star(rng, {3e5, 2e5}, int(state.range(0)))));
  geo::Ring clip;
  for (int i = 0; i < 8; ++i) {
    clip.push_back({7e5 * std::cos(M_PI * i / 4), 7e5 * std::sin(M_PI * i / 4)});
  }
  const bool components = state.range(1) != 0;
  for (auto _ : state) {
    for (const geo::Ring& s : subjects) {
      if (components) {
        benchmark::DoNotOptimize(geo::ClipSutherlandHodgmanComponents(s, clip));
      } else {
        benchmark::DoNotOptimize(geo::ClipSutherlandHodgman(s, clip));
      }
    }
  }
  state.SetItemsProcessed(state.iterations() * std::int64_t(subjects.size()));
  state.SetLabel(components ? "scalar, ghost edges removed" : "scalar, plain");
}
BENCHMARK(BM_SutherlandHodgman)->Args({16, 0})->Args({16, 1})->Args({64, 0})->Args({64, 1});

void BM_WeilerAtherton(benchmark::State& state) {
  std::mt19937_64 rng(7);
  std::vector<std::pair<geo::Polygon, geo::Polygon>> pairs;
  const int n = int(state.range(0));
  for (int i = 0; i < 16; ++i) {
    pairs.push_back({{Star(rng, {0, 0}, n)}, {Star(rng, {4e5, 3e5}, n)}});
  }
  const auto op = static_cast<geo::SetOperation>(state.range(1));
  for (auto _ : state) {
    for (const auto& [a, b] : pairs) benchmark::DoNotOptimize(geo::ClipWeilerAtherton(a, b, op));
  }
  state.SetItemsProcessed(state.iterations() * std::int64_t(pairs.size()));
  state.SetLabel(op == geo::SetOperation::kIntersection ? "scalar, intersection" : "scalar, union");
}
BENCHMARK(BM_WeilerAtherton)->Args({16, 0})->Args({16, 1})->Args({64, 0})->Args({64, 1});

}  // namespace

BENCHMARK_MAIN();
