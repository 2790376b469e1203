// The A-buffer's SIMD per-sample depth kernels (detail/abuffer.h DepthKernel)
// against the scalar SampleDepth: on every available target, every pattern
// and both f32 formats, random planes (depths past [0, 1] included, so the
// clamp is exercised) and random masks give bit-identical depths and owners,
// and ties keep the stored sample (the test is strict).
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "raster/detail/abuffer.h"
#include "raster/detail/fixed.h"
#include "raster/detail/simd.h"

namespace tessera::raster {
namespace {

struct Pattern {
  std::vector<std::int64_t> x, y;
  detail::SampleContext context;
  detail::SampleOffsets offsets;
};

Pattern MakePattern(int n, int bits, DepthFormat format) {
  Pattern p;
  const SamplePattern samples = *SamplePattern::Standard(n);
  for (const glm::dvec2& o : samples.offsets) {
    p.x.push_back(detail::OffsetToFixed(o.x, bits));
    p.y.push_back(detail::OffsetToFixed(o.y, bits));
  }
  p.context.subpixel_bits = bits;
  p.context.format = format;
  p.context.sample_x = &p.x;
  p.context.sample_y = &p.y;
  detail::FillSampleOffsets(p.context, p.offsets);
  return p;
}

TEST(ABuffer, SimdDepthKernelsEqualScalarSampleDepthOnEveryTarget) {
  std::mt19937_64 rng(19);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> pixel(-50, 2000);
  constexpr std::size_t kPad = detail::kDepthLanePad;
  for (const DepthFormat format : {DepthFormat::kF32Reversed, DepthFormat::kF32}) {
    for (const int n : {1, 2, 4, 8, 16, 32, 64}) {
      const Pattern pattern = MakePattern(n, 8, format);
      for (const std::int64_t target : detail::AvailableTargets()) {
        const detail::DepthKernel kernel = detail::ChooseDepthKernel(target, "test");
        for (int trial = 0; trial < 60; ++trial) {
          detail::RasterTriangle t;
          t.depth = {pixel(rng) * 1.0, pixel(rng) * 1.0, 0.5 + 0.7 * u(rng), 1e-3 * u(rng),
                     1e-3 * u(rng)};
          detail::DepthPixel p{&t.depth, &pattern.offsets, pixel(rng), pixel(rng),
                               rng(),    format == DepthFormat::kF32Reversed,
                               static_cast<std::uint32_t>(trial)};
          if (n < 64) p.mask &= (std::uint64_t{1} << n) - 1;
          // Stored samples: random, or exactly the plane's value (a tie).
          std::vector<float> depths(n + kPad);
          kernel.depths(p, depths.data());
          std::vector<float> stored(n + kPad, 7.0f);
          std::vector<std::uint32_t> owner(n + kPad, 1000u);
          for (int s = 0; s < n; ++s) {
            const std::int64_t sx = detail::SampleToFixed(p.px, pattern.x[s], 8);
            const std::int64_t sy = detail::SampleToFixed(p.py, pattern.y[s], 8);
            const float d = detail::SampleDepth(t, sx, sy, 8, format);
            ASSERT_EQ(depths[s], d) << "target " << target << " n=" << n << " s=" << s;
            stored[s] = (rng() % 3 == 0) ? d : static_cast<float>(0.5 + 0.6 * u(rng));
          }
          std::vector<float> ref_depth = stored, simd_depth = stored;
          std::vector<std::uint32_t> ref_owner = owner, simd_owner = owner;
          detail::DepthTestReference(t, pattern.context, p, ref_depth.data(), ref_owner.data());
          kernel.test(p, simd_depth.data(), simd_owner.data());
          ASSERT_EQ(simd_depth, ref_depth) << "target " << target << " n=" << n;
          ASSERT_EQ(simd_owner, ref_owner) << "target " << target << " n=" << n;
        }
      }
    }
  }
}

}  // namespace
}  // namespace tessera::raster
