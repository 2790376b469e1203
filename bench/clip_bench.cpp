// Clipping benchmarks: the three segment clippers on one seeded random segment set
// (segments/s, with trivial accept/reject rates and intersections per segment as
// counters), Sutherland-Hodgman and Weiler-Atherton in polygons/s: both on one
// seeded set of star polygons against an octagon window (with the set's trivial
// accept/reject rates), and Weiler-Atherton's set operations on star pairs.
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

// A star-shaped (concave) ring of `count` lattice vertices around `centre`,
// at distances radius/2 … radius.
geo::Polygon::value_type Star(std::mt19937_64& rng, glm::dvec2 centre, int count,
                              double radius = 1e6) {
  geo::Polygon::value_type ring;
  for (int i = 0; i < count; ++i) {
    const double t = 2.0 * M_PI * (i + 0.5 * Uniform(rng, 0, 1)) / count;
    const double r = Uniform(rng, 0.5, 1.0) * radius;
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

// The polygon set both polygon clippers run on: 64 star subjects (radius
// 1.5e5…3e5) with centres uniform in [-1.2e6, 1.2e6]², against the octagon of
// radius 7e5 at the origin, so that some subjects lie inside the window, some
// outside and the rest cross it. Lattice coordinates (Weiler-Atherton's input).
struct PolygonSet {
  std::vector<geo::Polygon::value_type> subjects;
  geo::Polygon::value_type window;
  double trivial_accept = 0, trivial_reject = 0;  // shares of the set
};

// Positive when p is left of the directed edge a → b.
double Side(glm::i64vec2 a, glm::i64vec2 b, glm::i64vec2 p) {
  return double(b.x - a.x) * double(p.y - a.y) - double(b.y - a.y) * double(p.x - a.x);
}

// The polygon analogues of Cohen-Sutherland's trivial cases against a convex
// counter-clockwise window: accept when every vertex is inside every edge,
// reject when every vertex is outside one edge (the edge separates them).
void Classify(PolygonSet& set) {
  const auto& w = set.window;
  for (const auto& ring : set.subjects) {
    bool inside = true, separated = false;
    for (std::size_t e = 0; e < w.size(); ++e) {
      const glm::i64vec2 a = w[e], b = w[(e + 1) % w.size()];
      bool all_out = true;
      for (const glm::i64vec2 v : ring) {
        if (Side(a, b, v) < 0) inside = false;
        if (Side(a, b, v) >= 0) all_out = false;
      }
      separated = separated || all_out;
    }
    set.trivial_accept += inside ? 1.0 : 0.0;
    set.trivial_reject += separated ? 1.0 : 0.0;
  }
  set.trivial_accept /= double(set.subjects.size());
  set.trivial_reject /= double(set.subjects.size());
}

PolygonSet WindowSet(int vertices) {
  std::mt19937_64 rng(6);
  PolygonSet set;
  for (int i = 0; i < 64; ++i) {
    const glm::dvec2 centre(Uniform(rng, -1.2e6, 1.2e6), Uniform(rng, -1.2e6, 1.2e6));
    set.subjects.push_back(Star(rng, centre, vertices, 3e5));
  }
  for (int i = 0; i < 8; ++i) {
    set.window.push_back({std::llround(7e5 * std::cos(M_PI * i / 4)),
                          std::llround(7e5 * std::sin(M_PI * i / 4))});
  }
  Classify(set);
  return set;
}

void ReportTrivial(benchmark::State& state, const PolygonSet& set) {
  state.SetItemsProcessed(state.iterations() * std::int64_t(set.subjects.size()));
  state.counters["trivial_accept"] = set.trivial_accept;
  state.counters["trivial_reject"] = set.trivial_reject;
}

void BM_SutherlandHodgman(benchmark::State& state) {
  const PolygonSet set = WindowSet(int(state.range(0)));
  std::vector<geo::Ring> subjects;
  for (const auto& ring : set.subjects) subjects.push_back(Real(ring));
  const geo::Ring clip = Real(set.window);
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
  ReportTrivial(state, set);
  state.SetLabel(components ? "scalar, ghost edges removed" : "scalar, plain");
}
BENCHMARK(BM_SutherlandHodgman)->Args({16, 0})->Args({16, 1})->Args({64, 0})->Args({64, 1});

// Weiler-Atherton intersection on Sutherland-Hodgman's set: the same polygons/s.
void BM_WeilerAtherton_Window(benchmark::State& state) {
  const PolygonSet set = WindowSet(int(state.range(0)));
  const geo::Polygon window = {set.window};
  for (auto _ : state) {
    for (const auto& ring : set.subjects) {
      benchmark::DoNotOptimize(
          geo::ClipWeilerAtherton({ring}, window, geo::SetOperation::kIntersection));
    }
  }
  ReportTrivial(state, set);
  state.SetLabel("scalar, intersection with the window");
}
BENCHMARK(BM_WeilerAtherton_Window)->Arg(16)->Arg(64);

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
