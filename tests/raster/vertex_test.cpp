// The SIMD vertex kernel (vertex_simd.cpp) against the scalar vertex stage,
// its oracle, on every Highway target this CPU runs: clip positions and
// outcodes must be the same bits for random vertices (fixed seeds) mixed
// with NaN, Inf, huge coordinates and points on or next to every frame
// plane, for windows of every length around the lane counts, with holes in
// the used mask, for whole-mesh ranges, and for gathered corner lists with
// ids out of range; and the screen projection, snap half-way cases included.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "raster/detail/fixed.h"
#include "raster/detail/setup.h"
#include "raster/detail/simd.h"
#include "raster/detail/vertex.h"

namespace tessera::raster {
namespace {

using detail::ClipSpaceVertices;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Projection-like transforms: w = -z (so near/far ties are exact for
// integer z), a generic dense one, and one whose huge entries overflow
// double for large coordinates (non-finite clip positions from finite input).
std::vector<glm::dmat4> Transforms(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  glm::dmat4 perspective(0.0);
  perspective[0][0] = 1.0;
  perspective[1][1] = 1.0;
  perspective[2][2] = -1.0;
  perspective[3][2] = -0.5;
  perspective[2][3] = -1.0;
  glm::dmat4 dense;
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) dense[c][r] = u(rng);
  }
  glm::dmat4 huge = dense;
  huge[0][0] = 1e300;
  huge[1][3] = -3e299;
  return {glm::dmat4(1.0), perspective, dense, huge};
}

// Coordinates on and next to the planes of `planes` for w = 1 (identity)
// and w = -z (perspective): ±1, the near/far distances, the guard-band
// boundaries and their float neighbours.
std::vector<float> BoundaryValues(const detail::FramePlanes& planes) {
  std::vector<float> out = {0.0f, -0.0f, 1.0f, -1.0f, 0.5f, -0.5f, 2.0f, -2.0f, 100.0f, -100.0f};
  for (const auto& p : planes.planes) {
    for (const double v : {p.offset, p.normal.w, -p.normal.w, p.normal.w - 1.0, p.normal.w + 1.0}) {
      const float f = static_cast<float>(v);
      for (const float g : {f, -f, std::nextafter(f, kInf), std::nextafter(f, -kInf)}) {
        out.push_back(g);
      }
    }
  }
  return out;
}

// n vertices: uniform in a range that straddles the view, with every
// `special`-th coordinate taken from the boundary values, huge values, NaN
// or Inf.
scene::Mesh RandomVertices(std::mt19937_64& rng, std::size_t n,
                           const std::vector<float>& boundary) {
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  std::uniform_int_distribution<int> pick(0, 39);
  const auto coordinate = [&]() -> float {
    const int p = pick(rng);
    if (p < 24) return u(rng);
    if (p < 36) return boundary[static_cast<std::size_t>(rng() % boundary.size())];
    switch (p) {
      case 36:
        return kNaN;
      case 37:
        return (rng() & 1) ? kInf : -kInf;
      case 38:
        return std::numeric_limits<float>::max();
      default:
        return -3e37f;
    }
  };
  scene::Mesh m;
  for (std::size_t i = 0; i < n; ++i) {
    m.x.push_back(coordinate());
    m.y.push_back(coordinate());
    m.z.push_back(coordinate());
  }
  return m;
}

// The same bits, except that any NaN equals any NaN: which operand's
// payload and sign an x86 add propagates depends on an operand order the
// compiler may commute, and setup rejects every non-finite vertex anyway
// (its outcode, compared exactly, is kOutNonFinite on both sides).
bool SameValue(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b) ||
         (std::isnan(a) && std::isnan(b));
}

void ExpectSameSlot(const ClipSpaceVertices& want, const ClipSpaceVertices& got, std::size_t j,
                    const std::string& what) {
  EXPECT_TRUE(SameValue(want.x[j], got.x[j])) << what << " slot " << j;
  EXPECT_TRUE(SameValue(want.y[j], got.y[j])) << what << " slot " << j;
  EXPECT_TRUE(SameValue(want.z[j], got.z[j])) << what << " slot " << j;
  EXPECT_TRUE(SameValue(want.w[j], got.w[j])) << what << " slot " << j;
  EXPECT_EQ(want.outcode[j], got.outcode[j]) << what << " slot " << j;
}

// Every target this CPU and build run, as detail/simd.h lists them.
std::vector<std::int64_t> Targets() {
  const std::vector<std::int64_t> targets = detail::AvailableTargets();
  EXPECT_FALSE(targets.empty());
  return targets;
}

TEST(RasterVertex, ScalarOutcodeIsComputeOutcodeOfTheClipPosition) {
  std::mt19937_64 rng(11);
  const detail::FramePlanes planes = detail::MakeFramePlanes(0.5, 100.0, 160, 90, 16);
  const scene::Mesh mesh = RandomVertices(rng, 500, BoundaryValues(planes));
  const std::vector<glm::dmat4> transforms = Transforms(rng);
  for (const glm::dmat4& mvp : transforms) {
    ClipSpaceVertices out;
    detail::TransformVertices(mesh, mvp, planes, out);
    int non_finite = 0, tied = 0;
    for (std::size_t i = 0; i < mesh.num_vertices(); ++i) {
      EXPECT_EQ(out.outcode[i], detail::ComputeOutcode(planes, out.Position(i)));
      non_finite += (out.outcode[i] & detail::kOutNonFinite) != 0;
      tied += out.x[i] == out.w[i] || out.x[i] == -out.w[i] || out.y[i] == out.w[i];
    }
    EXPECT_GT(non_finite, 0);
    // With w = 1 some vertices lie exactly on a frustum plane.
    if (&mvp == &transforms.front()) {
      EXPECT_GT(tied, 0);
    }
  }
}

TEST(RasterVertex, SimdWindowEqualsScalarOnEveryTarget) {
  for (const int bits : {4, 8, 16}) {
    std::mt19937_64 rng(100 + bits);
    const detail::FramePlanes planes = detail::MakeFramePlanes(0.5, 100.0, 160, 90, bits);
    const scene::Mesh mesh = RandomVertices(rng, 300, BoundaryValues(planes));
    for (const glm::dmat4& mvp : Transforms(rng)) {
      for (const std::int64_t target : Targets()) {
        // Every length from 0 to past two widest vectors, at odd offsets,
        // with the used mask full, empty or random.
        for (std::size_t count = 0; count <= 40; ++count) {
          const std::size_t first = (count * 7) % 29;
          for (int holes = 0; holes < 3; ++holes) {
            std::vector<std::uint8_t> used(count, holes == 0 ? 1 : 0);
            if (holes == 2) {
              for (std::uint8_t& u : used) u = static_cast<std::uint8_t>(rng() & 1);
            }
            ClipSpaceVertices want, got;
            detail::ResizeClipSpaceVertices(count, want);
            detail::ResizeClipSpaceVertices(count, got);
            detail::TransformVertexWindow(0, mesh, mvp, planes, first, count, used.data(), want);
            detail::TransformVertexWindow(target, mesh, mvp, planes, first, count, used.data(),
                                          got);
            const std::string what = std::string(hwy::TargetName(target)) + " bits " +
                                     std::to_string(bits) + " count " + std::to_string(count);
            for (std::size_t j = 0; j < count; ++j) {
              if (used[j]) ExpectSameSlot(want, got, j, what);
            }
          }
        }
        // A whole mesh in one window (the main loop over full vectors).
        std::vector<std::uint8_t> all(mesh.num_vertices(), 1);
        ClipSpaceVertices want, got;
        detail::TransformVertices(mesh, mvp, planes, want);
        detail::ResizeClipSpaceVertices(mesh.num_vertices(), got);
        detail::TransformVertexWindow(target, mesh, mvp, planes, 0, mesh.num_vertices(), all.data(),
                                      got);
        for (std::size_t j = 0; j < mesh.num_vertices(); ++j) {
          ExpectSameSlot(want, got, j, hwy::TargetName(target));
        }
        // Ranges with slot = vertex (the A-buffer's whole-mesh stage),
        // ragged at both ends; slots outside the range stay untouched.
        for (const std::size_t begin : {std::size_t{0}, std::size_t{3}, std::size_t{17}}) {
          const std::size_t end = mesh.num_vertices() - begin / 2;
          ClipSpaceVertices range;
          detail::ResizeClipSpaceVertices(mesh.num_vertices(), range);
          std::fill(range.outcode.begin(), range.outcode.end(), std::uint32_t{0xFFFF});
          detail::TransformVertexRange(target, mesh, mvp, planes, begin, end, range);
          for (std::size_t j = 0; j < mesh.num_vertices(); ++j) {
            if (j >= begin && j < end) {
              ExpectSameSlot(want, range, j, hwy::TargetName(target));
            } else {
              EXPECT_EQ(range.outcode[j], 0xFFFF) << "slot " << j << " outside the range";
            }
          }
        }
      }
    }
  }
}

TEST(RasterVertex, SimdCornerListEqualsScalarOnEveryTarget) {
  std::mt19937_64 rng(5);
  const detail::FramePlanes planes = detail::MakeFramePlanes(0.5, 100.0, 160, 90, 8);
  const scene::Mesh mesh = RandomVertices(rng, 200, BoundaryValues(planes));
  const auto n = static_cast<std::uint32_t>(mesh.num_vertices());
  for (const glm::dmat4& mvp : Transforms(rng)) {
    for (const std::int64_t target : Targets()) {
      for (std::size_t count = 0; count <= 40; ++count) {
        // Random ids, about one in eight out of range (setup reports those).
        std::vector<std::uint32_t> ids(count);
        for (std::uint32_t& id : ids) {
          id = (rng() % 8 == 0) ? n + static_cast<std::uint32_t>(rng() % 3)
                                : static_cast<std::uint32_t>(rng() % n);
        }
        if (count == 5) ids[2] = std::numeric_limits<std::uint32_t>::max();
        ClipSpaceVertices want, got;
        detail::ResizeClipSpaceVertices(count, want);
        detail::ResizeClipSpaceVertices(count, got);
        detail::TransformVertexList(0, mesh, mvp, planes, ids.data(), count, want);
        detail::TransformVertexList(target, mesh, mvp, planes, ids.data(), count, got);
        for (std::size_t j = 0; j < count; ++j) {
          if (ids[j] < n) ExpectSameSlot(want, got, j, hwy::TargetName(target));
        }
      }
    }
  }
  // A mesh without vertices: every id is out of range and nothing is read.
  const scene::Mesh empty;
  const std::uint32_t ids[3] = {0, 1, 2};
  for (const std::int64_t target : Targets()) {
    ClipSpaceVertices got;
    detail::ResizeClipSpaceVertices(3, got);
    detail::TransformVertexList(target, empty, glm::dmat4(1.0), planes, ids, 3, got);
  }
}

// setup's scalar projection of one clip position (setup.h ScreenPosition):
// divide, scene::ClipToScreen, SnapToFixed, z/w and 1/w.
detail::ScreenPosition ScalarProjection(const detail::ProjectionParams& p,
                                        const ClipSpaceVertices& clip, std::size_t j) {
  const glm::dvec2 s = scene::ClipToScreen(clip.x[j], clip.y[j], clip.w[j], p.width, p.height);
  detail::ScreenPosition out;
  out.fixed = {detail::SnapToFixed(s.x, p.subpixel_bits),
               detail::SnapToFixed(s.y, p.subpixel_bits)};
  out.x = s.x;
  out.y = s.y;
  out.d = clip.z[j] / clip.w[j];
  out.inv_w = 1.0 / clip.w[j];
  return out;
}

void ExpectSameProjection(const detail::ScreenPosition& want, const detail::ScreenPosition& got,
                          const std::string& what) {
  const auto bits = [](double v) { return std::bit_cast<std::uint64_t>(v); };
  EXPECT_EQ(want.fixed.x, got.fixed.x) << what;
  EXPECT_EQ(want.fixed.y, got.fixed.y) << what;
  EXPECT_EQ(bits(want.x), bits(got.x)) << what;
  EXPECT_EQ(bits(want.y), bits(got.y)) << what;
  EXPECT_EQ(bits(want.d), bits(got.d)) << what;
  EXPECT_EQ(bits(want.inv_w), bits(got.inv_w)) << what;
}

void AddClip(ClipSpaceVertices& c, double x, double y, double z, double w) {
  c.x.push_back(x);
  c.y.push_back(y);
  c.z.push_back(z);
  c.w.push_back(w);
  c.outcode.push_back(0);
}

TEST(RasterVertex, SimdProjectionEqualsScalarOnEveryTarget) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  std::uniform_real_distribution<double> depth(0.5, 1000.0);
  for (const int bits : {4, 8, 12, 16}) {
    for (const std::int64_t target : Targets()) {
      for (std::size_t count = 0; count <= 40; ++count) {
        // Random positions inside the guard band, for every tail length.
        ClipSpaceVertices clip;
        for (std::size_t j = 0; j < count; ++j) {
          const double w = depth(rng);
          AddClip(clip, u(rng) * w, u(rng) * w, u(rng) * w, w);
        }
        const detail::ProjectionParams params{1920, 1080, bits};
        detail::ScreenCorners got;
        detail::ProjectVerticesSimd(target, params, clip, got);
        ASSERT_EQ(got.size(), count);
        for (std::size_t j = 0; j < count; ++j) {
          ExpectSameProjection(ScalarProjection(params, clip, j), got.At(j),
                               std::string(hwy::TargetName(target)) + " slot " + std::to_string(j));
        }
      }
    }
  }
}

TEST(RasterVertex, SimdSnapRoundsHalvesAwayFromZeroLikeLlround) {
  // A 1x1 viewport with w = 1 maps x to x_s = (x + 1)/2 and y to
  // y_s = (1 - y)/2 exactly, so x_s·2^bits can be put on k + 1/2 (positive and
  // negative halves) and on its neighbouring doubles.
  const detail::ProjectionParams params{1, 1, 8};
  const double scale = detail::FixedScale(params.subpixel_bits);
  ClipSpaceVertices clip;
  for (int k = -70; k <= 70; ++k) {
    const double px = (k + 0.5) / scale;
    const double x = 2.0 * px - 1.0;
    const double y = 1.0 - 2.0 * px;
    for (const double dx : {x, std::nextafter(x, 1e9), std::nextafter(x, -1e9)}) {
      AddClip(clip, dx, y, 0.25, 1.0);
    }
  }
  ASSERT_EQ(std::fmod(scene::ClipToScreen(clip.x[0], 0.0, 1.0, 1, 1).x * scale, 1.0), -0.5);
  for (const std::int64_t target : Targets()) {
    detail::ScreenCorners got;
    detail::ProjectVerticesSimd(target, params, clip, got);
    int negative_halves = 0;
    for (std::size_t j = 0; j < clip.x.size(); ++j) {
      const detail::ScreenPosition want = ScalarProjection(params, clip, j);
      ExpectSameProjection(want, got.At(j),
                           std::string(hwy::TargetName(target)) + " slot " + std::to_string(j));
      negative_halves += want.fixed.y < 0 && j % 3 == 0;
    }
    EXPECT_GT(negative_halves, 30);
    // Spot checks against the rounding rule itself: 0.5 -> 1, -0.5 -> -1, 2.5 -> 3.
    EXPECT_EQ(got.fx[3 * 70], 1);
    EXPECT_EQ(got.fx[3 * 69], -1);
    EXPECT_EQ(got.fx[3 * 72], 3);
  }
}

}  // namespace
}  // namespace tessera::raster
