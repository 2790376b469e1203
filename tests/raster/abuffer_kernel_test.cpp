// The A-buffer's SIMD kernels against their scalar references, bit for bit,
// on every target this CPU runs: the front test (detail/abuffer.h
// FrontSamples), the fused transparent block kernel (FrontBlock: every box
// shape, its int32 coverage lanes up to their bound) and the fused opaque
// kernel (OpaqueRectFn). The tile paths built on them are held against the
// simple path in abuffer_fast_test.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "raster/detail/abuffer.h"
#include "raster/detail/abuffer_tile.h"
#include "raster/detail/fixed.h"
#include "raster/detail/simd.h"
#include "raster/raster.h"
#include "raster/test_abuffer.h"
#include "raster/test_oracle.h"

namespace tessera::raster {
namespace {

using testing::PatternSamples;

TEST(ABufferFast, FrontSamplesEqualTheScalarReferenceOnEveryTarget) {
  std::mt19937_64 rng(73);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> pixel(-50, 2000);
  constexpr std::size_t kPad = detail::kDepthLanePad;
  for (const DepthFormat format : {DepthFormat::kF32Reversed, DepthFormat::kF32}) {
    for (const int n : {1, 2, 4, 8, 16, 32, 64}) {
      const PatternSamples samples(n, format, 8);
      const detail::SampleContext& context = samples.context;
      const detail::SampleOffsets& offsets = samples.offsets;
      for (const std::int64_t target : detail::AvailableTargets()) {
        const detail::DepthKernel kernel = detail::ChooseDepthKernel(target, "test");
        for (int trial = 0; trial < 200; ++trial) {
          detail::RasterTriangle t;
          // Planes past [0, 1] clamp to 0 or 1 (zero depths, equal depths).
          t.depth = {pixel(rng) * 1.0, pixel(rng) * 1.0, 0.5 + 0.7 * u(rng), 1e-3 * u(rng),
                     (trial % 9 == 0) ? 0.0 : 1e-3 * u(rng)};
          detail::DepthPixel p{&t.depth, &offsets, pixel(rng), pixel(rng), rng(),
                               format == DepthFormat::kF32Reversed, 0};
          if (n < 64) p.mask &= (std::uint64_t{1} << n) - 1;
          std::vector<float> depths(n + kPad);
          kernel.depths(p, depths.data());
          // Opaque samples: random, the sample's own depth (a tie) or NaN.
          std::vector<float> opaque(n + kPad, 0.5f);
          for (int s = 0; s < n; ++s) {
            const std::uint64_t pick = rng() % 6;
            opaque[s] = pick == 0   ? depths[s]
                        : pick == 1 ? std::nanf("")
                                    : static_cast<float>(0.5 + 0.6 * u(rng));
          }
          detail::FrontSamples simd, reference;
          kernel.front(p, opaque.data(), simd);
          detail::FrontSamplesReference(t, context, p, opaque.data(), reference);
          ASSERT_EQ(simd.front, reference.front) << "target " << target << " n=" << n;
          ASSERT_EQ(simd.undecided, reference.undecided) << "target " << target << " n=" << n;
          if (reference.front == 0) continue;
          // Equal as values (+0 and -0 may differ: the fast path takes the
          // scalar loop for zero depths), bit for bit otherwise.
          ASSERT_EQ(simd.nearest, reference.nearest) << "target " << target << " n=" << n;
          ASSERT_EQ(simd.farthest, reference.farthest) << "target " << target << " n=" << n;
          if (reference.nearest != 0.0f) {
            ASSERT_EQ(std::bit_cast<std::uint32_t>(simd.nearest),
                      std::bit_cast<std::uint32_t>(reference.nearest));
          }
        }
      }
    }
  }
}

// One call of the fused transparent kernel on a triangle and a box, with
// opaque samples that are random, the triangle's own depth there (a tie) or
// NaN; rows `stride` pixels apart, the buffer ending kDepthLanePad floats
// after the box's last sample.
struct BlockCase {
  detail::RasterTriangle t;
  detail::FrontBlock block;
  std::vector<float> opaque;
};

void PrepareBlock(const PatternSamples& samples, const detail::DepthKernel& kernel, int stride_px,
                  std::mt19937_64& rng, BlockCase& c) {
  const int n = static_cast<int>(samples.x.size());
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  detail::FrontBlock& b = c.block;
  b.triangle = &c.t;
  b.offsets = &samples.offsets;
  b.full_mask = n >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << n) - 1;
  b.subpixel_bits = samples.context.subpixel_bits;
  b.reversed = samples.context.format == DepthFormat::kF32Reversed;
  const int w = b.x1 - b.x0 + 1, h = b.y1 - b.y0 + 1;
  b.opaque_row_stride = static_cast<std::size_t>(stride_px) * n;
  c.opaque.assign(b.opaque_row_stride * (h - 1) + static_cast<std::size_t>(w) * n +
                      detail::kDepthLanePad, 0.5f);
  std::vector<float> depths(n + detail::kDepthLanePad);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const detail::DepthPixel p{&c.t.depth, &samples.offsets, b.x0 + x, b.y0 + y, b.full_mask,
                                 b.reversed, 0};
      kernel.depths(p, depths.data());
      for (int k = 0; k < n; ++k) {
        const std::uint64_t pick = rng() % 6;
        c.opaque[y * b.opaque_row_stride + x * n + k] =
            pick == 0   ? depths[k]
            : pick == 1 ? std::nanf("")
                        : static_cast<float>(0.5 + 0.6 * u(rng));
      }
    }
  }
  b.opaque = c.opaque.data();
}

// The kernel's pixels are the reference's: the same pixels, masks and front
// and undecided samples; nearest and farthest equal as values where the
// front is not empty (+0 and -0 may differ: the fast path takes the scalar
// loop for zero depths), bit for bit otherwise.
void ExpectBlockMatches(const PatternSamples& samples, const detail::DepthKernel& kernel,
                        const detail::FrontBlock& block, const std::string& where) {
  std::vector<detail::FrontPixel> simd(detail::kFrontBlockPixels);
  std::vector<detail::FrontPixel> reference(detail::kFrontBlockPixels);
  const int count = kernel.front_block(block, simd.data());
  ASSERT_EQ(count, detail::FrontBlockReference(samples.context, block, reference.data())) << where;
  for (int i = 0; i < count; ++i) {
    const detail::FrontPixel& a = simd[i];
    const detail::FrontPixel& b = reference[i];
    const std::string what = where + " pixel " + std::to_string(b.px) + "," + std::to_string(b.py);
    ASSERT_EQ(a.px, b.px) << what;
    ASSERT_EQ(a.py, b.py) << what;
    ASSERT_EQ(a.mask, b.mask) << what;
    ASSERT_EQ(a.front.front, b.front.front) << what;
    ASSERT_EQ(a.front.undecided, b.front.undecided) << what;
    if (b.front.front == 0) continue;
    ASSERT_EQ(a.front.nearest, b.front.nearest) << what;
    ASSERT_EQ(a.front.farthest, b.front.farthest) << what;
    if (b.front.nearest != 0.0f) {
      ASSERT_EQ(std::bit_cast<std::uint32_t>(a.front.nearest),
                std::bit_cast<std::uint32_t>(b.front.nearest)) << what;
    }
    if (b.front.farthest != 0.0f) {
      ASSERT_EQ(std::bit_cast<std::uint32_t>(a.front.farthest),
                std::bit_cast<std::uint32_t>(b.front.farthest)) << what;
    }
  }
}

// A random triangle of vertices in [lo, hi] on the sub-pixel grid, in
// positive order, with a random depth plane around the box at (x, y): one
// that clamps to 0 or 1 (zero depths, equal depths) one time in nine, one
// of zero slopes at -0 (negative zeros) one in eleven, NaN one in thirteen.
bool RandomBlockTriangle(std::mt19937_64& rng, std::int64_t lo, std::int64_t hi, int trial,
                         detail::RasterTriangle& t) {
  std::uniform_int_distribution<std::int64_t> coord(lo, hi);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::array<detail::FixedPoint, 3> v;
  for (auto& p : v) p = {coord(rng), coord(rng)};
  if (detail::TwiceSignedArea(v[0], v[1], v[2]) == 0) return false;
  if (detail::TwiceSignedArea(v[0], v[1], v[2]) < 0) std::swap(v[1], v[2]);
  t.edges = detail::MakeTriangleEdges(v);
  t.depth = {u(rng) * 20, u(rng) * 20, 0.5 + 0.7 * u(rng), 0.05 * u(rng),
             (trial % 9 == 0) ? 0.0 : 0.05 * u(rng)};
  if (trial % 11 == 5) t.depth = {u(rng) * 20, u(rng) * 20, -0.0, 0.0, 0.0};
  if (trial % 13 == 7) t.depth.ddx = std::nan("");
  return true;
}

// A triangle of RandomBlockTriangle (~20 px, the first that has an area
// from `trial` on; trial left past it) and a w x h box at a random origin
// near the triangle.
BlockCase RandomBoxCase(std::mt19937_64& rng, int& trial, int w, int h) {
  BlockCase c;
  while (!RandomBlockTriangle(rng, -1500, 4500, trial, c.t)) ++trial;
  ++trial;
  c.block.x0 = static_cast<int>(rng() % 16) - 4;
  c.block.y0 = static_cast<int>(rng() % 16) - 4;
  c.block.x1 = c.block.x0 + w - 1;
  c.block.y1 = c.block.y0 + h - 1;
  return c;
}

std::string Where(std::int64_t target, int n, const detail::FrontBlock& b) {
  return "target " + std::to_string(target) + " n=" + std::to_string(n) + " box " +
         std::to_string(b.x0) + ".." + std::to_string(b.x1) + " x " + std::to_string(b.y0) +
         ".." + std::to_string(b.y1) + (b.full ? " full" : "");
}

TEST(ABufferFast, FusedBlockKernelEqualsTheScalarReferenceOnEveryTarget) {
  std::mt19937_64 rng(91);
  for (const DepthFormat format : {DepthFormat::kF32Reversed, DepthFormat::kF32}) {
    for (int n = 1; n <= 64; n += n < 17 ? 1 : 7) {  // every count to 17, then some up to 64
      const PatternSamples samples(n, format, 8);
      for (const std::int64_t target : detail::AvailableTargets()) {
        const detail::DepthKernel kernel = detail::ChooseDepthKernel(target, "test");
        for (int trial = 0; trial < 40; ++trial) {
          BlockCase c;
          // ~20 px on the 8-bit grid.
          if (!RandomBlockTriangle(rng, -1500, 4500, trial, c.t)) continue;
          c.block.x0 = static_cast<int>(rng() % 20) - 4;
          c.block.y0 = static_cast<int>(rng() % 20) - 4;
          c.block.x1 = c.block.x0 + static_cast<int>(rng() % 8);
          c.block.y1 = c.block.y0 + static_cast<int>(rng() % 8);
          c.block.full = trial % 13 == 0;
          const int w = c.block.x1 - c.block.x0 + 1;
          PrepareBlock(samples, kernel, trial % 2 == 0 ? w : w + 3, rng, c);
          ExpectBlockMatches(samples, kernel, c.block, Where(target, n, c.block));
          if (HasFatalFailure()) return;
        }
      }
    }
  }
}

// The unrolled patterns lay several pixels into a vector (4 and 8 samples)
// or a pixel into several: every box shape up to 8 x 8 and as wide as a
// block may be (64 x 1), partly and fully covered, in both depth orders.
TEST(ABufferFast, FusedBlockKernelEqualsTheScalarReferenceOnEveryBoxShape) {
  std::mt19937_64 rng(17);
  for (const DepthFormat format : {DepthFormat::kF32Reversed, DepthFormat::kF32}) {
    for (const int n : {1, 2, 4, 8, 16, 32, 64}) {
      const PatternSamples samples(n, format, 8);
      for (const std::int64_t target : detail::AvailableTargets()) {
        const detail::DepthKernel kernel = detail::ChooseDepthKernel(target, "test");
        std::vector<std::array<int, 2>> shapes = {{64, 1}, {32, 2}, {1, 64}, {2, 32}};
        for (int w = 1; w <= 8; ++w) {
          for (int h = 1; h <= 8; ++h) shapes.push_back({w, h});
        }
        int trial = 0;
        for (const auto& [w, h] : shapes) {
          for (const bool full : {false, true}) {
            BlockCase c = RandomBoxCase(rng, trial, w, h);
            c.block.full = full;
            PrepareBlock(samples, kernel, w + static_cast<int>(rng() % 2), rng, c);
            ExpectBlockMatches(samples, kernel, c.block, Where(target, n, c.block));
            if (HasFatalFailure()) return;
          }
        }
      }
    }
  }
}

// The kernel computes depths only for the groups of pixels its coverage
// pass kept: boxes of which no pixel is covered (nothing written), every
// pixel is (by the edges, not the full flag) or a single pixel is, on box
// shapes up to 8 x 8, 16 x 4, 64 x 1 and 1 x 64, in both depth orders.
TEST(ABufferFast, FusedBlockKernelKeepsNoneOneOrEveryPixelOfABox) {
  std::mt19937_64 rng(23);
  for (const DepthFormat format : {DepthFormat::kF32Reversed, DepthFormat::kF32}) {
    for (const int n : {1, 4, 5, 8, 16, 32, 64}) {
      const PatternSamples samples(n, format, 8);
      for (const std::int64_t target : detail::AvailableTargets()) {
        const detail::DepthKernel kernel = detail::ChooseDepthKernel(target, "test");
        std::vector<std::array<int, 2>> shapes = {{64, 1}, {1, 64}, {16, 4}};
        for (int w = 1; w <= 8; w += 1 + w / 4) {
          for (int h = 1; h <= 8; h += 1 + h / 4) shapes.push_back({w, h});
        }
        int trial = 1, singles = 0;
        for (const auto& [w, h] : shapes) {
          for (const int kind : {0, 1, 2}) {  // none, every, one pixel covered
            BlockCase c = RandomBoxCase(rng, trial, w, h);
            // Vertices on the 8-bit grid: far off the box; around it with
            // a margin of 2^16 units (256 px); or a triangle of about half a
            // pixel at the box's pixel (px, py) (4 px margin off the rest).
            const std::int64_t px = c.block.x0 + static_cast<int>(rng() % w);
            const std::int64_t py = c.block.y0 + static_cast<int>(rng() % h);
            std::array<detail::FixedPoint, 3> v;
            if (kind == 0) {
              v = {{{20000, 20000}, {30000, 20000}, {20000, 30000}}};
            } else if (kind == 1) {
              v = {{{-65536, -65536}, {131072, -65536}, {-65536, 131072}}};
            } else {
              v = {{{px * 256 + 20, py * 256 + 20},
                    {px * 256 + 240, py * 256 + 20},
                    {px * 256 + 20, py * 256 + 240}}};
            }
            if (detail::TwiceSignedArea(v[0], v[1], v[2]) < 0) std::swap(v[1], v[2]);
            c.t.edges = detail::MakeTriangleEdges(v);
            PrepareBlock(samples, kernel, w + static_cast<int>(rng() % 2), rng, c);
            const std::string where = Where(target, n, c.block) + " kind " + std::to_string(kind);
            ExpectBlockMatches(samples, kernel, c.block, where);
            if (HasFatalFailure()) return;
            std::vector<detail::FrontPixel> pixels(detail::kFrontBlockPixels);
            const int count = kernel.front_block(c.block, pixels.data());
            if (kind == 0) {
              EXPECT_EQ(count, 0) << where;
            } else if (kind == 1) {
              EXPECT_EQ(count, w * h) << where;
            } else {  // a sparse pattern may miss the triangle
              EXPECT_LE(count, 1) << where;
              singles += count;
            }
          }
        }
        EXPECT_GT(singles, 0) << "target " << target << " n=" << n;
      }
    }
  }
}

// The largest biased edge value over the samples of the box, by brute force.
std::int64_t LargestEdgeValue(const detail::FrontBlock& b, const PatternSamples& samples) {
  std::int64_t largest = 0;
  const int bits = b.subpixel_bits;
  for (int py = b.y0; py <= b.y1; ++py) {
    for (int px = b.x0; px <= b.x1; ++px) {
      for (std::size_t s = 0; s < samples.x.size(); ++s) {
        const std::int64_t sx = detail::SampleToFixed(px, samples.x[s], bits);
        const std::int64_t sy = detail::SampleToFixed(py, samples.y[s], bits);
        for (const detail::Edge& e : b.triangle->edges) {
          const std::int64_t v = detail::EvaluateEdge(e, sx, sy) + e.bias;
          largest = std::max(largest, v < 0 ? -v : v);
        }
      }
    }
  }
  return largest;
}

// Triangles whose edge values over the box reach 2^31: where
// FrontBlockFitsInt32 allows the int32 lanes it is right (by brute force)
// and they agree with the reference with values beyond 2^30; where it does
// not, the int64 lanes do. Sub-pixel grids of 4, 8 and 16 bits.
TEST(ABufferFast, FusedBlockKernelNarrowLanesHoldUpToTheirBound) {
  std::mt19937_64 rng(5);
  constexpr std::int64_t kInt32Max = std::numeric_limits<std::int32_t>::max();
  for (const int bits : {4, 8, 16}) {
    for (const int n : {4, 8, 16, 5}) {
      const PatternSamples samples(n, DepthFormat::kF32Reversed, bits);
      // Edge values of about 2^32 over the box: twice the area of a
      // triangle of side 1.5·2^16 units, or on a 16-bit grid (where a
      // pixel is 2^16 units) an edge of 2^13 units times 8 pixels.
      const std::int64_t side = std::int64_t{3} << (bits == 16 ? 11 : 15);
      for (const std::int64_t target : detail::AvailableTargets()) {
        const detail::DepthKernel kernel = detail::ChooseDepthKernel(target, "test");
        int narrow = 0, wide = 0;
        std::int64_t largest_narrow = 0;
        for (int trial = 0; trial < 300; ++trial) {
          BlockCase c;
          if (!RandomBlockTriangle(rng, 0, side, trial, c.t)) continue;
          // A box anywhere over the triangle's pixels, and a little past them.
          const int pixels = static_cast<int>(side >> bits);
          c.block.x0 = static_cast<int>(rng() % static_cast<std::uint64_t>(pixels + 8)) - 4;
          c.block.y0 = static_cast<int>(rng() % static_cast<std::uint64_t>(pixels + 8)) - 4;
          c.block.x1 = c.block.x0 + static_cast<int>(rng() % 8);
          c.block.y1 = c.block.y0 + static_cast<int>(rng() % 8);
          c.t.depth.x0 += c.block.x0;  // the plane's depths around the box
          c.t.depth.y0 += c.block.y0;
          PrepareBlock(samples, kernel, c.block.x1 - c.block.x0 + 1, rng, c);
          const std::int64_t largest = LargestEdgeValue(c.block, samples);
          if (detail::FrontBlockFitsInt32(c.block)) {
            ASSERT_LE(largest, kInt32Max) << Where(target, n, c.block);
            ++narrow;
            largest_narrow = std::max(largest_narrow, largest);
          } else {
            ++wide;
          }
          ExpectBlockMatches(samples, kernel, c.block, Where(target, n, c.block));
          if (HasFatalFailure()) return;
        }
        EXPECT_GT(narrow, 20) << "bits " << bits << " n=" << n;
        EXPECT_GT(wide, 20) << "bits " << bits << " n=" << n;
        EXPECT_GT(largest_narrow, kInt32Max / 2) << "bits " << bits << " n=" << n;
      }
    }
  }
}

TEST(ABufferFast, OpaqueRectEqualsTheScalarReferenceOnEveryTarget) {
  std::mt19937_64 rng(29);
  std::uniform_int_distribution<std::int64_t> coord(-600, 3000);  // 8-bit grid: ~14 px
  // Edges as long as the fixed-point range allows (|dx|, |dy| < 2^31).
  std::uniform_int_distribution<std::int64_t> far(-(std::int64_t{1} << 30),
                                                  (std::int64_t{1} << 30) - 1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  constexpr std::size_t kPad = detail::kDepthLanePad;
  for (const DepthFormat format : {DepthFormat::kF32Reversed, DepthFormat::kF32}) {
    for (const int bits : {4, 8, 16}) {
      // A coordinate on the 8-bit grid moved to this one.
      const auto scaled = [&](std::int64_t c) {
        return bits >= 8 ? c * (std::int64_t{1} << (bits - 8))
                         : c / (std::int64_t{1} << (8 - bits));
      };
      for (const int n : {1, 2, 4, 8, 16, 32, 64}) {
        const PatternSamples samples(n, format, bits);
        const detail::SampleContext& context = samples.context;
        const detail::SampleOffsets& offsets = samples.offsets;
        for (const std::int64_t target : detail::AvailableTargets()) {
          const detail::DepthKernel kernel = detail::ChooseDepthKernel(target, "test");
          for (int trial = 0; trial < 60; ++trial) {
            std::array<detail::FixedPoint, 3> v;
            for (auto& p : v) {
              p = trial % 10 == 9 ? detail::FixedPoint{far(rng), far(rng)}
                                  : detail::FixedPoint{scaled(coord(rng)), scaled(coord(rng))};
            }
            if (detail::TwiceSignedArea(v[0], v[1], v[2]) == 0) continue;
            if (detail::TwiceSignedArea(v[0], v[1], v[2]) < 0) std::swap(v[1], v[2]);
            detail::RasterTriangle t;
            t.edges = detail::MakeTriangleEdges(v);
            // Planes past [0, 1] clamp to 0 or 1; flat ones tie with themselves.
            t.depth = {u(rng) * 10, u(rng) * 10, 0.5 + 0.7 * u(rng), 0.05 * u(rng),
                       (trial % 5 == 0) ? 0.0 : 0.05 * u(rng)};
            detail::OpaqueRect rect;
            rect.triangle = &t;
            rect.offsets = &offsets;
            rect.subpixel_bits = bits;
            rect.x0 = -3 + static_cast<int>(rng() % 6);
            rect.x1 = rect.x0 + static_cast<int>(rng() % 12);
            rect.y0 = -3 + static_cast<int>(rng() % 6);
            rect.y1 = rect.y0 + static_cast<int>(rng() % 12);
            rect.full = trial % 7 == 0;
            rect.reversed = format == DepthFormat::kF32Reversed;
            rect.id = static_cast<std::uint32_t>(trial);
            // Rows farther apart than the rectangle is wide: the stride counts.
            const int width = rect.x1 - rect.x0 + 1, height = rect.y1 - rect.y0 + 1;
            rect.row_stride = static_cast<std::size_t>(width + 2) * n;
            const std::size_t size = rect.row_stride * height + kPad;
            // Stored depths: random, the clear value or the triangle's own
            // depth at the sample (a tie, which keeps the stored owner).
            std::vector<float> own(size, ClearDepth(format));
            std::vector<std::uint32_t> own_owner(size, kNoHit);
            detail::OpaqueRect first = rect;
            first.full = true;
            first.depth = own.data();
            first.owner = own_owner.data();
            detail::OpaqueRectReference(t, context, first);
            std::vector<float> depth(size);
            std::vector<std::uint32_t> owner(size);
            for (std::size_t k = 0; k < size; ++k) {
              const std::uint64_t pick = rng() % 4;
              depth[k] = pick == 0   ? own[k]
                         : pick == 1 ? ClearDepth(format)
                                     : static_cast<float>(0.5 + 0.6 * u(rng));
              owner[k] = static_cast<std::uint32_t>(rng() % 1000);
            }
            std::vector<float> simd_depth = depth;
            std::vector<std::uint32_t> simd_owner = owner;
            rect.depth = simd_depth.data();
            rect.owner = simd_owner.data();
            kernel.opaque_rect(rect);
            rect.depth = depth.data();
            rect.owner = owner.data();
            detail::OpaqueRectReference(t, context, rect);
            for (std::size_t k = 0; k < size; ++k) {
              ASSERT_EQ(std::bit_cast<std::uint32_t>(simd_depth[k]),
                        std::bit_cast<std::uint32_t>(depth[k]))
                  << "target " << target << " n=" << n << " trial " << trial << " at " << k;
              ASSERT_EQ(simd_owner[k], owner[k]) << "target " << target << " n=" << n;
            }
          }
        }
      }
    }
  }
}

// Random transparent fragments over few surfaces (so that some merge), with
// depths drawn from a few values (ties, +0 and -0 among them).

}  // namespace
}  // namespace tessera::raster
