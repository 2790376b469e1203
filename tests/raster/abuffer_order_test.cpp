// The A-buffer's exact per-sample order (raster/detail/abuffer_order.h): the
// tile stage's crossing test equals its pairwise definition on random lists;
// on random transparent scenes the exact order changes nothing but the
// crossing pixels' per-sample depths (the lists themselves, and every pixel
// that is not crossing, are those of the zmin order bit for bit); the
// crossing pixels are exactly the lists the definition names; and each kept
// depth lies in its fragment's own interval.
#include "raster/detail/abuffer_order.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "raster/detail/abuffer.h"
#include "raster/detail/abuffer_tile.h"
#include "raster/detail/simd.h"
#include "raster/raster.h"
#include "raster/test_abuffer.h"
#include "shade/shade.h"

namespace tessera::raster {
namespace {

// The definition: two fragments sharing a sample whose intervals
// [depth_far, depth] overlap or touch, and no NaN depth in the list.
bool PairwiseCrossing(DepthFormat format, const std::vector<Fragment>& list) {
  bool crossing = false;
  for (std::size_t i = 0; i < list.size(); ++i) {
    for (std::size_t j = i + 1; j < list.size(); ++j) {
      const bool share = (list[i].coverage & list[j].coverage) != 0;
      // Apart: one's farthest is strictly nearer than the other's nearest.
      const bool apart = DepthCloser(format, list[i].depth_far, list[j].depth) ||
                         DepthCloser(format, list[j].depth_far, list[i].depth);
      crossing = crossing || (share && !apart);
    }
  }
  for (const Fragment& f : list) {
    if (std::isnan(f.depth) || std::isnan(f.depth_far)) return false;
  }
  return crossing;
}

// The tile stage's test is each target's crossing kernel (CrossingRow),
// and IsCrossingList its scalar reference: both must equal the definition.
TEST(ABufferOrder, CrossingTestEqualsItsPairwiseDefinition) {
  std::mt19937_64 rng(17);
  std::vector<detail::DepthKernel> kernels;
  for (const std::int64_t target : detail::AvailableTargets()) {
    kernels.push_back(detail::ChooseDepthKernel(target, "test"));
  }
  int crossing = 0, apart = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const DepthFormat format = trial % 2 ? DepthFormat::kF32Reversed : DepthFormat::kF32;
    const bool reversed = format == DepthFormat::kF32Reversed;
    // Up to 40 fragments (more than the sweep keeps active at once), depths
    // on a coarse grid so that intervals touch, coverage over 1 to 64
    // samples (whole vectors of every target and parts of them), now and
    // then a NaN or an infinite depth.
    const int n = 1 + static_cast<int>(rng() % (trial % 10 == 0 ? 40 : 8));
    const int samples = trial % 7 == 0 ? 1 + static_cast<int>(rng() % 64) : 4 << (rng() % 5);
    const std::uint64_t full = samples == 64 ? ~0ull : (1ull << samples) - 1;
    std::vector<Fragment> list(static_cast<std::size_t>(n));
    for (Fragment& f : list) {
      const float a = static_cast<float>(rng() % 32) / 32.0f;
      const float b = a + static_cast<float>(rng() % 4) / 32.0f;
      f.depth = reversed ? b : a;  // the nearer end
      f.depth_far = reversed ? a : b;
      f.coverage = rng() % 3 == 0 ? full : (rng() & full) | (1ull << (rng() % samples));
      f.mesh_id = static_cast<std::uint32_t>(rng() % 3);
      f.prim_id = static_cast<std::uint32_t>(rng() % 100);
      if (rng() % 500 == 0) f.depth_far = std::nanf("");
      if (rng() % 300 == 0) {  // an end at infinity, the interval still in order
        const float nearest_inf = reversed ? HUGE_VALF : -HUGE_VALF;
        (rng() % 2 ? f.depth : f.depth_far) = rng() % 2 ? nearest_inf : -nearest_inf;
        if (DepthCloser(format, f.depth_far, f.depth)) std::swap(f.depth, f.depth_far);
      }
    }
    // The list's order, as the tile stage leaves it (NaN lists unsorted).
    if (std::none_of(list.begin(), list.end(),
                     [](const Fragment& f) { return std::isnan(f.depth_far); })) {
      std::sort(list.begin(), list.end(), [&](const Fragment& x, const Fragment& y) {
        return detail::FragmentBefore(format, x, y);
      });
    }
    const bool expected = PairwiseCrossing(format, list);
    ASSERT_EQ(detail::IsCrossingList(format, list.data(), list.size()), expected)
        << "trial " << trial;
    // Each kernel, on a row of three: this list between two that are not
    // crossing (empty, and one fragment), with flags that must be kept.
    const detail::PixelList lists[3] = {{nullptr, 0}, {list.data(), n}, {list.data(), 1}};
    for (std::size_t k = 0; k < kernels.size(); ++k) {
      std::uint8_t flags[3] = {detail::kListApproximated, 0, 0};
      kernels[k].crossing_row({lists, 3, samples, reversed, flags});
      const std::uint8_t want = expected ? detail::kListCrossing : 0;
      ASSERT_EQ(flags[0], detail::kListApproximated) << "trial " << trial << " kernel " << k;
      ASSERT_EQ(flags[1], want) << "trial " << trial << " kernel " << k;
      ASSERT_EQ(flags[2], 0) << "trial " << trial << " kernel " << k;
    }
    (expected ? crossing : apart) += 1;
  }
  EXPECT_GT(crossing, 2000);
  EXPECT_GT(apart, 2000);
}

FragmentBuffer Render(const scene::Scene& s, RenderOptions o) {
  FragmentBuffer b;
  Stats stats;
  RasterizeABuffer(s, o, *SamplePattern::Standard(o.samples), {&b, nullptr}, stats);
  EXPECT_EQ(stats.counts.at("abuffer.crossing_pixels"),
            static_cast<std::int64_t>(b.crossing_pixels.size()));
  return b;
}

TEST(ABufferOrder, ExactOrderKeepsTheListsAndAddsOnlyCrossingPixels) {
  // Transparent instances of random triangles (crossing each other, some
  // clipped into fan pieces, some sharing a depth plane).
  const scene::Scene s = testing::RandomScene(41, 1200, 96, 64, 4);
  for (int samples : {1, 4, 16, 64}) {
    SCOPED_TRACE(std::to_string(samples) + " samples");
    RenderOptions o;
    o.method = Method::kABuffer;
    o.samples = samples;
    o.abuffer_order = ABufferOrder::kZmin;
    const FragmentBuffer zmin = Render(s, o);
    o.abuffer_order = ABufferOrder::kExact;
    const FragmentBuffer exact = Render(s, o);
    EXPECT_TRUE(zmin.crossing_pixels.empty());
    FragmentBuffer lists = exact;  // the lists alone
    lists.crossing_pixels.clear();
    lists.crossing_first.clear();
    lists.crossing_depth.clear();
    testing::ExpectSameLists(lists, zmin, "exact against zmin");
    // The crossing pixels are those the definition names.
    std::vector<std::uint32_t> expected;
    for (std::size_t p = 0; p < exact.num_pixels(); ++p) {
      const std::vector<Fragment> list(exact.fragments.begin() + exact.first[p],
                                       exact.fragments.begin() + exact.first[p + 1]);
      if (PairwiseCrossing(exact.depth_format, list)) {
        expected.push_back(static_cast<std::uint32_t>(p));
      }
    }
    EXPECT_EQ(exact.crossing_pixels, expected);
    if (samples > 1) {
      EXPECT_GT(expected.size(), 20u);
    }
    ASSERT_TRUE(exact.CrossingProblem().empty()) << exact.CrossingProblem();
    // Each kept depth of a covered sample lies in its fragment's interval.
    const std::size_t n = exact.pattern.offsets.size();
    for (std::size_t k = 0; k < exact.crossing_pixels.size(); ++k) {
      const std::size_t p = exact.crossing_pixels[k];
      for (std::uint32_t j = exact.first[p]; j < exact.first[p + 1]; ++j) {
        const Fragment& f = exact.fragments[j];
        for (std::size_t smp = 0; smp < n; ++smp) {
          if (!(f.coverage >> smp & 1)) continue;
          const float d =
              exact.crossing_depth[exact.crossing_first[k] + (j - exact.first[p]) * n + smp];
          EXPECT_FALSE(DepthCloser(exact.depth_format, d, f.depth)) << p << " " << j << " " << smp;
          EXPECT_FALSE(DepthCloser(exact.depth_format, f.depth_far, d)) << p << " " << j;
        }
      }
    }
    // Pixels that do not cross resolve to the same colour bits.
    shade::ShadeOptions so;
    so.shading = shade::Shading::kFlat;
    const Image a = shade::ResolveFragments(exact, s, so);
    const Image b = shade::ResolveFragments(zmin, s, so);
    std::size_t differing = 0;
    for (std::size_t p = 0; p < a.pixels.size(); ++p) {
      const bool crossing = exact.CrossingIndex(p) >= 0;
      if (!crossing) {
        ASSERT_EQ(a.pixels[p], b.pixels[p]) << "pixel " << p;
      }
      differing += a.pixels[p] != b.pixels[p] ? 1 : 0;
    }
    if (samples > 1) {
      EXPECT_GT(differing, 0u);  // the order does change crossing pixels
    }
  }
}

TEST(ABufferOrder, CrossingPixelsAreTheSameForEveryThreadCountTileSizeAndPath) {
  const scene::Scene s = testing::RandomScene(43, 900, 80, 48, 3);
  RenderOptions o;
  o.method = Method::kABuffer;
  o.samples = 16;
  const SamplePattern pattern = *SamplePattern::Standard(o.samples);
  FragmentBuffer base;
  {
    Stats stats;
    detail::RasterizeABufferOnPath(s, o, pattern, {&base, nullptr},
                                   detail::ABufferTilePath::kSimple, stats);
  }
  ASSERT_GT(base.crossing_pixels.size(), 10u);
  for (int threads : {1, 2, 3}) {
    for (int tile : {16, 64}) {
      o.threads = threads;
      o.tile_px = tile;
      Stats stats;
      FragmentBuffer fast;
      detail::RasterizeABufferOnPath(s, o, pattern, {&fast, nullptr},
                                     detail::ABufferTilePath::kFast, stats);
      testing::ExpectSameLists(
          fast, base, std::to_string(threads) + " threads, " + std::to_string(tile) + " px");
    }
  }
}

}  // namespace
}  // namespace tessera::raster
