// A-buffer test scenes and list comparison shared by the A-buffer tests
// (abuffer_fast_test: fast path against the simple one; abuffer_workspace_test:
// kept frame memory against fresh frames).
#pragma once

#include <bit>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/core.h"
#include "raster/detail/abuffer.h"
#include "raster/detail/fixed.h"
#include "raster/detail/tile.h"
#include "raster/test_oracle.h"
#include "scene/scene.h"

namespace tessera::raster::testing {

/// The n samples of SamplePattern::Standard on a grid of `bits` sub-pixel
/// bits (for a count it has no pattern of, the first n of its 64), with the
/// sample context and pixel offsets the A-buffer's kernels take. Not
/// copyable: the context points into it.
struct PatternSamples {
  PatternSamples(int n, DepthFormat format, int bits) {
    SamplePattern pattern = SamplePattern::Standard(n).value_or(*SamplePattern::Standard(64));
    pattern.offsets.resize(static_cast<std::size_t>(n));
    for (const glm::dvec2& o : pattern.offsets) {
      x.push_back(detail::OffsetToFixed(o.x, bits));
      y.push_back(detail::OffsetToFixed(o.y, bits));
    }
    context.format = format;
    context.subpixel_bits = bits;
    context.sample_x = &x;
    context.sample_y = &y;
    detail::FillSampleOffsets(context, offsets);
  }
  PatternSamples(const PatternSamples&) = delete;
  PatternSamples& operator=(const PatternSamples&) = delete;

  std::vector<std::int64_t> x, y;
  detail::SampleContext context;
  detail::SampleOffsets offsets;
};

// n random triangles over `instances` instances (odd ones transparent with
// opacity 0.4), some of them crossing the near plane (clipped into fan
// pieces of one primitive) and some sharing one depth plane (equal depths).
inline scene::Scene RandomScene(std::uint64_t seed, int n, int width, int height, int instances) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Scene s = testing::MakeScene(width, height, testing::Camera90());
  for (int i = 0; i < instances; ++i) {
    scene::Mesh m;
    for (int t = 0; t < n / instances; ++t) {
      const double size = (t % 5 == 0) ? 1.5 : 0.3;
      glm::dvec3 c(u(rng) * 3, u(rng) * 3, -4 + 3.2 * u(rng));
      if (t % 11 == 0) {
        // Across the near plane (0.5): clipped into fan pieces.
        c = glm::dvec3(u(rng) * 0.4, u(rng) * 0.4, -0.6);
        testing::AddTriangle(m, c + glm::dvec3(-0.5, -0.4, 0.45), c + glm::dvec3(0.5, -0.3, -0.5),
                             c + glm::dvec3(0.1, 0.5, 0.1 * u(rng)));
        continue;
      }
      if (t % 7 == 0) {
        // Parallel to the image plane at a depth every instance shares.
        c.z = -3.0;
        testing::AddTriangle(m, c + size * glm::dvec3(u(rng), u(rng), 0),
                             c + size * glm::dvec3(u(rng), u(rng), 0),
                             c + size * glm::dvec3(u(rng), u(rng), 0));
        continue;
      }
      testing::AddTriangle(m, c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                           c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                           c + size * glm::dvec3(u(rng), u(rng), u(rng)));
    }
    testing::AddInstance(s, m, glm::dmat4(1.0));
    s.instances.back().material.opacity = (i % 2 == 1) ? 0.4f : 1.0f;
  }
  return s;
}

/// Asserts that two fragment buffers hold the same lists bit for bit.
inline void ExpectSameLists(const FragmentBuffer& a, const FragmentBuffer& b,
                            const std::string& what) {
  ASSERT_EQ(a.first, b.first) << what;
  ASSERT_EQ(a.approximated, b.approximated) << what;
  ASSERT_EQ(a.fragments.size(), b.fragments.size()) << what;
  for (std::size_t i = 0; i < a.fragments.size(); ++i) {
    const Fragment& x = a.fragments[i];
    const Fragment& y = b.fragments[i];
    ASSERT_EQ(std::bit_cast<std::uint32_t>(x.depth), std::bit_cast<std::uint32_t>(y.depth))
        << what << " fragment " << i;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(x.depth_far), std::bit_cast<std::uint32_t>(y.depth_far))
        << what << " fragment " << i;
    ASSERT_EQ(x.mesh_id, y.mesh_id) << what << " fragment " << i;
    ASSERT_EQ(x.prim_id, y.prim_id) << what << " fragment " << i;
    ASSERT_EQ(x.coverage, y.coverage) << what << " fragment " << i;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(x.alpha), std::bit_cast<std::uint32_t>(y.alpha)) << what;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(x.b1), std::bit_cast<std::uint32_t>(y.b1)) << what;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(x.b2), std::bit_cast<std::uint32_t>(y.b2)) << what;
    ASSERT_EQ(x.merged, y.merged) << what << " fragment " << i;
  }
  // The exact order's per-sample depths of crossing pixels, likewise.
  ASSERT_EQ(a.crossing_pixels, b.crossing_pixels) << what;
  ASSERT_EQ(a.crossing_first, b.crossing_first) << what;
  ASSERT_EQ(a.crossing_depth.size(), b.crossing_depth.size()) << what;
  for (std::size_t i = 0; i < a.crossing_depth.size(); ++i) {
    ASSERT_EQ(std::bit_cast<std::uint32_t>(a.crossing_depth[i]),
              std::bit_cast<std::uint32_t>(b.crossing_depth[i]))
        << what << " crossing depth " << i;
  }
}

}  // namespace tessera::raster::testing
