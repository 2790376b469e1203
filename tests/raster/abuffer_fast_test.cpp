// The A-buffer's fast tile path against its oracles, bit for bit: deferred
// insertion (AppendFragment, SettleList) against InsertFragment on random
// fragment sequences; whole frames of the fast path (RasterizeABufferTile)
// against the simple one (RasterizeABufferTileSimple) on random scenes and on
// layers of pixel-sized triangles with fixed seeds, for every target,
// pattern, depth format, budget (overflow included) and tile size; and the
// fast opaque phase on scenes of pixel-sized triangles. Its SIMD kernels
// against their scalar references: abuffer_kernel_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "raster/detail/abuffer.h"
#include "raster/detail/abuffer_tile.h"
#include "raster/raster.h"
#include "raster/test_abuffer.h"
#include "raster/test_oracle.h"

namespace tessera::raster {
namespace {

using testing::ExpectSameLists;
using testing::RandomScene;

Fragment RandomFragment(std::mt19937_64& rng) {
  static const float kDepths[] = {0.0f, -0.0f, 0.25f, 0.5f, 0.5f, 0.75f, 1.0f, 0.3f, 0.6f};
  Fragment f;
  f.depth = kDepths[rng() % 9];
  f.depth_far = std::max(f.depth, kDepths[rng() % 9]);
  f.mesh_id = static_cast<std::uint32_t>(rng() % 3);
  f.prim_id = static_cast<std::uint32_t>(rng() % 4);
  f.coverage = rng() | 1;
  f.alpha = 0.1f + 0.1f * static_cast<float>(rng() % 8);
  f.b1 = static_cast<float>(rng() % 100) / 100.0f;
  f.b2 = static_cast<float>(rng() % 100) / 100.0f;
  return f;
}

TEST(ABufferFast, DeferredInsertionEqualsSortedInsertion) {
  std::mt19937_64 rng(5);
  for (const DepthFormat format : {DepthFormat::kF32Reversed, DepthFormat::kF32}) {
    for (const int budget : {1, 2, 3, 8, 32}) {
      for (int trial = 0; trial < 400; ++trial) {
        const int n = static_cast<int>(rng() % (2 * budget + 4));
        std::vector<Fragment> sequence;
        for (int i = 0; i < n; ++i) sequence.push_back(RandomFragment(rng));
        const std::uint64_t full = ~std::uint64_t{0};
        std::vector<Fragment> a(budget + 1), b(budget + 1), replay(budget + 1);
        detail::PixelList sorted{a.data()}, deferred{b.data()};
        deferred.arrival_order = true;
        detail::ListCounts sorted_counts, deferred_counts;
        for (const Fragment& f : sequence) {
          detail::InsertFragment(format, budget, full, f, sorted, sorted_counts);
          detail::AppendFragment(format, budget, full, f, deferred, deferred_counts, replay.data());
        }
        if (deferred.arrival_order) {
          detail::SettleList(format, budget, full, deferred, replay.data(), false);
        }
        ASSERT_EQ(deferred.count, sorted.count) << "budget " << budget << " trial " << trial;
        ASSERT_EQ(deferred.approximated, sorted.approximated);
        ASSERT_EQ(deferred_counts.insertions, sorted_counts.insertions);
        ASSERT_EQ(deferred_counts.merged, sorted_counts.merged);
        for (int i = 0; i < sorted.count; ++i) {
          ASSERT_EQ(std::bit_cast<std::uint32_t>(a[i].depth),
                    std::bit_cast<std::uint32_t>(b[i].depth));
          ASSERT_EQ(std::bit_cast<std::uint32_t>(a[i].depth_far),
                    std::bit_cast<std::uint32_t>(b[i].depth_far));
          ASSERT_EQ(a[i].mesh_id, b[i].mesh_id);
          ASSERT_EQ(a[i].prim_id, b[i].prim_id);
          ASSERT_EQ(a[i].coverage, b[i].coverage);
          ASSERT_EQ(a[i].alpha, b[i].alpha);
          ASSERT_EQ(a[i].b1, b[i].b1);
          ASSERT_EQ(a[i].b2, b[i].b2);
        }
      }
    }
  }
}

// Both lists hold the same fragments, bit for bit.
void ExpectSameList(const detail::PixelList& a, const detail::PixelList& b, const std::string& what) {
  ASSERT_EQ(a.count, b.count) << what;
  ASSERT_EQ(a.approximated, b.approximated) << what;
  for (int i = 0; i < a.count; ++i) {
    const Fragment& x = a.slots[i];
    const Fragment& y = b.slots[i];
    ASSERT_EQ(std::bit_cast<std::uint32_t>(x.depth), std::bit_cast<std::uint32_t>(y.depth)) << what;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(x.depth_far), std::bit_cast<std::uint32_t>(y.depth_far))
        << what;
    ASSERT_EQ(x.mesh_id, y.mesh_id) << what;
    ASSERT_EQ(x.prim_id, y.prim_id) << what;
    ASSERT_EQ(x.coverage, y.coverage) << what;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(x.alpha), std::bit_cast<std::uint32_t>(y.alpha)) << what;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(x.b1), std::bit_cast<std::uint32_t>(y.b1)) << what;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(x.b2), std::bit_cast<std::uint32_t>(y.b2)) << what;
  }
}

// Phase 3 of the fast path in small: transparent fragments of distinct
// surfaces (NaN, ties, +-0, negative and infinite depths) appended and settled as
// distinct, then opaque fragments of new surfaces (one covering every
// sample, which culls, or several partial ones) by InsertNewSurface, against
// InsertFragment of the same sequence, at budgets that overflow.
TEST(ABufferFast, SettledDistinctSurfacesAndNewSurfacesEqualSortedInsertion) {
  std::mt19937_64 rng(11);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  detail::ListCounts all;  // what the trials exercised
  for (const DepthFormat format : {DepthFormat::kF32Reversed, DepthFormat::kF32}) {
    for (const int budget : {1, 2, 3, 5, 8, 32}) {
      for (int trial = 0; trial < 400; ++trial) {
        const std::string what = "budget " + std::to_string(budget) + " trial " +
                                 std::to_string(trial);
        const std::uint64_t full = 0xFFFF;
        std::vector<Fragment> a(budget + 1), b(budget + 1), replay(budget + 1);
        detail::PixelList sorted{a.data()}, deferred{b.data()};
        deferred.arrival_order = true;
        detail::ListCounts sorted_counts, deferred_counts;
        const int n = static_cast<int>(rng() % (budget + 1));
        for (int i = 0; i < n; ++i) {
          Fragment f = RandomFragment(rng);
          f.mesh_id = 1 + static_cast<std::uint32_t>(rng() % 2);
          f.prim_id = static_cast<std::uint32_t>(i);  // distinct surfaces
          static const float kOther[] = {-0.5f, -0.25f, -std::numeric_limits<float>::infinity(),
                                         std::numeric_limits<float>::infinity(), 2.0f};
          if (rng() % 8 == 0) f.depth = kOther[rng() % 5];
          if (rng() % 16 == 0) f.depth = nan;
          detail::InsertFragment(format, budget, full, f, sorted, sorted_counts);
          detail::AppendFragment(format, budget, full, f, deferred, deferred_counts, replay.data());
        }
        ASSERT_TRUE(deferred.arrival_order) << what;  // at most the budget: appended
        detail::SettleList(format, budget, full, deferred, replay.data(), true);
        ASSERT_NO_FATAL_FAILURE(ExpectSameList(sorted, deferred, what + " settled"));
        // The opaque fragments: disjoint coverage, alpha 1, of mesh 0.
        std::uint64_t left = full;
        const int opaque = 1 + static_cast<int>(rng() % 3);
        for (int k = 0; k < opaque && left != 0; ++k) {
          Fragment f = RandomFragment(rng);
          f.mesh_id = 0;
          f.prim_id = static_cast<std::uint32_t>(k);
          f.alpha = 1.0f;
          f.coverage = k + 1 == opaque ? left : left & rng();
          if (f.coverage == 0) continue;
          left &= ~f.coverage;
          if (rng() % 16 == 0) f.depth = f.depth_far = nan;
          detail::InsertFragment(format, budget, full, f, sorted, sorted_counts);
          detail::InsertNewSurface(format, budget, full, f, deferred, deferred_counts);
          ASSERT_NO_FATAL_FAILURE(ExpectSameList(sorted, deferred, what + " opaque"));
        }
        ASSERT_EQ(deferred_counts.insertions, sorted_counts.insertions) << what;
        ASSERT_EQ(deferred_counts.merged, sorted_counts.merged) << what;
        ASSERT_EQ(deferred_counts.culled, sorted_counts.culled) << what;
        all.merged += sorted_counts.merged;
        all.culled += sorted_counts.culled;
      }
    }
  }
  EXPECT_GT(all.merged, 0);
  EXPECT_GT(all.culled, 0);
}

// Glass in small: layers of pixel-sized triangles (jittered grids that share
// their edges) in front of an opaque grid, two of them identical (equal
// depths, told apart by the mesh id), one slanted, each with a triangle
// across the near plane (clipped into fan pieces), and one behind the
// opaque grid (hidden where the grid covers it).
scene::Scene LayerScene(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Scene s = testing::MakeScene(83, 70, testing::Camera90());
  constexpr int kCells = 40;
  const double step = 5.0 / kCells;  // about 1.4 px at depth 3
  for (int layer = 0; layer < 5; ++layer) {
    if (layer == 3) rng.seed(seed);  // layer 2's grid again
    const double z = layer == 0 ? -3.4 : layer == 1 ? -3.1 : layer == 4 ? -3.6 : -2.9;
    const double slope = layer == 1 ? 0.15 : 0.0;
    std::vector<glm::dvec3> grid;
    for (int j = 0; j <= kCells; ++j) {
      for (int i = 0; i <= kCells; ++i) {
        const double x = -2.5 + i * step + 0.3 * step * u(rng);
        const double y = -2.5 + j * step + 0.3 * step * u(rng);
        grid.emplace_back(x, y, z + slope * x);
      }
    }
    scene::Mesh m;
    for (int j = 0; j < kCells; ++j) {
      for (int i = 0; i < kCells; ++i) {
        const auto at = [&](int di, int dj) { return grid[(j + dj) * (kCells + 1) + i + di]; };
        testing::AddTriangle(m, at(0, 0), at(1, 0), at(1, 1));
        testing::AddTriangle(m, at(0, 0), at(1, 1), at(0, 1));
      }
    }
    if (layer > 0) {
      testing::AddTriangle(m, glm::dvec3(-0.6, -0.5, -0.2), glm::dvec3(0.7, -0.4, -1.4),
                           glm::dvec3(0.1, 0.6, -0.45 - 0.1 * layer));
    }
    testing::AddInstance(s, m, glm::dmat4(1.0));
    s.instances.back().material.opacity = layer == 0 ? 1.0f : 0.3f;
  }
  return s;
}

// The options of the whole-frame tests: an A-buffer frame on two threads.
RenderOptions FrameOptions(const std::string& isa, int samples, DepthFormat depth, int budget,
                           int tile_px) {
  RenderOptions o;
  o.method = Method::kABuffer;
  o.samples = samples;
  o.isa = *ParseIsa(isa);
  o.depth = depth;
  o.abuffer_budget = budget;
  o.tile_px = tile_px;
  o.threads = 2;
  return o;
}

// One frame of `s` on each tile path, expected identical: the lists, the
// opaque samples and the list and clip counters. The fast path runs through
// `kept` when it is given (kept frame memory), the simple one through a fresh
// workspace; the fast frame's lists and stats are left in `fast` and
// `fast_stats` for the caller's checks of the scene.
void ExpectPathsAgree(const scene::Scene& s, const RenderOptions& o, const std::string& what,
                      FragmentBuffer& fast, Stats& fast_stats, ABufferWorkspace* kept = nullptr) {
  const SamplePattern pattern = *SamplePattern::Standard(o.samples);
  FragmentBuffer simple;
  VisibilityBuffer fast_opaque, simple_opaque;
  Stats simple_stats;
  ABufferWorkspace fast_fresh, simple_fresh;
  detail::RasterizeABufferOnPath(s, o, pattern, {&fast, &fast_opaque},
                                 detail::ABufferTilePath::kFast, fast_stats,
                                 kept != nullptr ? *kept : fast_fresh);
  detail::RasterizeABufferOnPath(s, o, pattern, {&simple, &simple_opaque},
                                 detail::ABufferTilePath::kSimple, simple_stats, simple_fresh);
  ExpectSameLists(fast, simple, what);
  testing::ExpectSameVisibility(fast_opaque, simple_opaque);
  for (const char* key : {"abuffer.insertions", "abuffer.merged", "abuffer.culled",
                          "abuffer.overflow_pixels", "triangles.clipped"}) {
    ASSERT_EQ(fast_stats.counts.at(key), simple_stats.counts.at(key)) << what << key;
  }
}

TEST(ABufferFast, FastTilePathEqualsTheSimpleOneOnLayersOfPixelSizedTriangles) {
  const std::vector<std::string> isas = testing::RunnableIsas();
  ASSERT_FALSE(isas.empty());
  int seed = 0;
  for (const std::string& isa : isas) {
    for (const int samples : {4, 16, 32}) {
      for (const DepthFormat depth : {DepthFormat::kF32Reversed, DepthFormat::kF32}) {
        const scene::Scene s = LayerScene(200 + ++seed);
        for (const int budget : {2, 32}) {
          const RenderOptions o =
              FrameOptions(isa, samples, depth, budget, seed % 2 == 0 ? 40 : 64);
          const std::string what = isa + " samples " + std::to_string(samples) + " budget " +
                                   std::to_string(budget);
          FragmentBuffer fast;
          Stats fast_stats;
          ASSERT_NO_FATAL_FAILURE(ExpectPathsAgree(s, o, what, fast, fast_stats));
          // Every pixel sees the three layers; the clipped triangles and the
          // grids' shared edges add more, which a budget of 2 merges.
          EXPECT_GT(fast_stats.counts.at("triangles.clipped"), 0) << what;
          EXPECT_GT(fast_stats.counts.at("abuffer.insertions"), 4 * 83 * 70) << what;
          if (budget == 2) {
            EXPECT_GT(fast_stats.counts.at("abuffer.merged"), 0) << what;
          }
        }
      }
    }
  }
}

TEST(ABufferFast, FastTilePathEqualsTheSimpleOneOnRandomScenes) {
  const std::vector<std::string> isas = testing::RunnableIsas();
  ASSERT_FALSE(isas.empty());
  // The fast path keeps its frame memory from configuration to
  // configuration (as a renderer does), the simple one starts fresh each
  // time: the lists must not depend on it.
  ABufferWorkspace kept;
  int seed = 0;
  for (const std::string& isa : isas) {
    for (const int samples : {1, 4, 16, 64}) {
      for (const DepthFormat depth :
           {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU24}) {
        ++seed;
        const scene::Scene s = RandomScene(1000 + seed, 300, 83, 70, 4);
        for (const int budget : {2, 32}) {
          // 40 px: a partial sub-tile in every tile.
          for (const int tile : {seed % 2 == 0 ? 40 : 64}) {
            const RenderOptions o = FrameOptions(isa, samples, depth, budget, tile);
            const std::string what = isa + " samples " + std::to_string(samples) + " budget " +
                                     std::to_string(budget) + " tile " + std::to_string(tile);
            FragmentBuffer fast;
            Stats fast_stats;
            ASSERT_NO_FATAL_FAILURE(ExpectPathsAgree(s, o, what, fast, fast_stats, &kept));
            // The scenes exercise what they are meant to.
            EXPECT_GT(fast_stats.counts.at("triangles.clipped"), 0) << what;
            if (budget == 2) {
              EXPECT_GT(fast_stats.counts.at("abuffer.merged"), 0) << what;
            }
          }
        }
      }
    }
  }
}

// An opaque scene of pixel-sized triangles (the fast opaque phase's case):
// a jittered grid of `cells` x `cells` quads, tilted in depth so that
// neighbouring triangles share edges and every pixel has several owners,
// drawn twice by identical instances (equal depths at every sample, which
// keep the first) and once more by a coarse transparent copy in front of
// part of it (lists that already hold fragments when the opaque ones go in).
scene::Scene TinyTriangleScene(std::uint64_t seed, int cells) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Scene s = testing::MakeScene(83, 70, testing::Camera90());
  const double cell = 4.0 / cells;  // about 1.4 px at z = -3 for 40 cells
  std::vector<glm::dvec3> grid;
  for (int j = 0; j <= cells; ++j) {
    for (int i = 0; i <= cells; ++i) {
      const double jitter = (i == 0 || j == 0 || i == cells || j == cells) ? 0.0 : 0.3;
      const double x = -2.0 + cell * (i + jitter * u(rng)), y = -2.0 + cell * (j + jitter * u(rng));
      grid.emplace_back(x, y, -3.0 + 0.3 * x + 0.1 * y + 0.01 * u(rng));
    }
  }
  scene::Mesh m;
  const auto at = [&](int i, int j) { return grid[static_cast<std::size_t>(j) * (cells + 1) + i]; };
  for (int j = 0; j < cells; ++j) {
    for (int i = 0; i < cells; ++i) {
      testing::AddTriangle(m, at(i, j), at(i + 1, j), at(i + 1, j + 1));
      testing::AddTriangle(m, at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  }
  testing::AddInstance(s, m, glm::dmat4(1.0));
  testing::AddInstance(s, m, glm::dmat4(1.0));
  scene::Mesh cover;
  testing::AddTriangle(cover, {-1.0, -1.5, -2.5}, {1.5, -1.0, -2.6}, {0.0, 1.2, -2.4});
  testing::AddInstance(s, cover, glm::dmat4(1.0));
  s.instances.back().material.opacity = 0.5f;
  return s;
}

TEST(ABufferFast, FastOpaquePhaseEqualsTheSimpleOneOnTinyTriangles) {
  const std::vector<std::string> isas = testing::RunnableIsas();
  ASSERT_FALSE(isas.empty());
  int seed = 0;
  for (const std::string& isa : isas) {
    for (const int samples : {1, 2, 4, 8, 16, 32, 64}) {
      for (const DepthFormat depth :
           {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU24, DepthFormat::kU16}) {
        ++seed;
        const int cells = seed % 2 == 0 ? 40 : 12;
        const scene::Scene s = TinyTriangleScene(300 + seed, cells);
        const RenderOptions o = FrameOptions(isa, samples, depth, seed % 3 == 0 ? 2 : 32,
                                             seed % 2 == 0 ? 40 : 64);
        const std::string what =
            isa + " samples " + std::to_string(samples) + " depth " + std::string(ToString(depth));
        FragmentBuffer fast;
        Stats fast_stats;
        ASSERT_NO_FATAL_FAILURE(ExpectPathsAgree(s, o, what, fast, fast_stats));
        // The scene has what it is meant to: pixels of several opaque
        // surfaces, and of one that covers all their samples.
        int shared = 0, whole = 0;
        for (std::size_t p = 0; p + 1 < fast.first.size(); ++p) {
          int opaque = 0;
          for (std::uint32_t k = fast.first[p]; k < fast.first[p + 1]; ++k) {
            if (fast.fragments[k].alpha < 1.0f) continue;
            ++opaque;
            if (fast.fragments[k].coverage ==
                (samples == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << samples) - 1)) {
              ++whole;
            }
          }
          if (opaque >= 2) ++shared;
        }
        if (samples >= 4) {
          EXPECT_GT(shared, cells == 40 ? 1000 : 100) << what;
        }
        if (cells == 12) {
          EXPECT_GT(whole, 0) << what;
        }
      }
    }
  }
}

}  // namespace
}  // namespace tessera::raster
