// Packet setup (setup_simd.cpp) against the scalar setup it vectorizes, on
// every SIMD target this CPU runs: record by record the same bytes
// (memcmp) and the same counters, both on synthetic corners (coordinates
// near the fixed-point limit, zero area, exactly collinear unsnapped
// corners whose depth plane needs the snapped ones, non-finite gradients,
// fast terms too large for fp32) and through SetupTriangles on random scenes
// that mix packets with clipped triangles, for every sub-pixel grid, depth
// format, sample count, cull set and front face; in both record kinds, the
// compact records standing for the full ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "raster/detail/frame.h"
#include "raster/detail/setup.h"
#include "raster/detail/simd.h"
#include "raster/test_oracle.h"

namespace tessera::raster {
namespace {

using testing::Camera90;
using testing::ShuffleVertices;

void ExpectSameBatch(const detail::SetupBatch& scalar, const detail::SetupBatch& packet,
                     const std::string& what) {
  ASSERT_EQ(scalar.triangles.size(), packet.triangles.size()) << what;
  for (std::size_t t = 0; t < scalar.triangles.size(); ++t) {
    ASSERT_EQ(
        std::memcmp(&scalar.triangles[t], &packet.triangles[t], sizeof(detail::RasterTriangle)), 0)
        << what << ": record " << t << " (prim " << scalar.triangles[t].prim << ")";
  }
  ASSERT_EQ(scalar.compact.size(), packet.compact.size()) << what;
  if (!scalar.compact.empty()) {
    ASSERT_EQ(std::memcmp(scalar.compact.data(), packet.compact.data(),
                          scalar.compact.size() * sizeof(detail::CompactTriangle)),
              0)
        << what << ": compact records";
  }
  ASSERT_EQ(scalar.small.size(), packet.small.size()) << what;
  if (!scalar.small.empty()) {
    ASSERT_EQ(std::memcmp(scalar.small.data(), packet.small.data(),
                          scalar.small.size() * sizeof(detail::SmallRecord)),
              0)
        << what << ": small records";
  }
  const detail::SetupCounts& a = scalar.counts;
  const detail::SetupCounts& b = packet.counts;
  EXPECT_EQ(a.frustum, b.frustum) << what;
  EXPECT_EQ(a.backface, b.backface) << what;
  EXPECT_EQ(a.zero_area, b.zero_area) << what;
  EXPECT_EQ(a.small, b.small) << what;
  EXPECT_EQ(a.rasterized, b.rasterized) << what;
  EXPECT_EQ(a.clipped, b.clipped) << what;
}

// The compact records of a batch stand for its full records (set up without
// SetupContext::compact): in order, one small record or stub per record
// whose box is not clamped away; expanded, the same edges, box, fast terms
// (all but the bound, which a small record does not keep) and prim; a
// record whose fast terms are not finite kept whole, byte for byte, under
// its wide record.
void ExpectCompactStandsFor(const detail::SetupBatch& full, const detail::SetupBatch& compact,
                            const detail::SetupContext& context, const std::string& what) {
  std::size_t next = 0, wide = 0;
  for (const detail::RasterTriangle& t : full.triangles) {
    if (t.px_min > t.px_max || t.py_min > t.py_max) continue;
    ASSERT_LT(next, compact.small.size()) << what;
    const detail::SmallRecord& s = compact.small[next++];
    detail::RasterTriangle e{};  // zeroed padding, as setup's records have
    if (s.wide()) {
      ASSERT_EQ(s.prim, wide++) << what;
      ASSERT_LT(s.prim, compact.compact.size()) << what;
      const detail::CompactTriangle& c = compact.compact[s.prim];
      if (!t.fast.finite) {
        ASSERT_LT(c.full, compact.triangles.size()) << what;
        EXPECT_EQ(std::memcmp(&compact.triangles[c.full], &t, sizeof t), 0) << what;
        continue;
      }
      ASSERT_EQ(c.full, detail::kNoFullRecord) << what;
      EXPECT_FALSE(detail::FitsSmallRecord(c, context.subpixel_bits)) << what;
      detail::ExpandCompact(c, e);
    } else {
      detail::ExpandSmall(s, context.subpixel_bits, context.width, context.height, e);
    }
    EXPECT_EQ(std::memcmp(&e.edges, &t.edges, sizeof t.edges), 0) << what << " prim " << t.prim;
    EXPECT_EQ(std::tie(e.fast.z0, e.fast.dz1, e.fast.dz2, e.fast.twice_area, e.fast.finite),
              std::tie(t.fast.z0, t.fast.dz1, t.fast.dz2, t.fast.twice_area, t.fast.finite))
        << what << " prim " << t.prim;
    EXPECT_EQ(std::tie(e.px_min, e.px_max, e.py_min, e.py_max, e.prim),
              std::tie(t.px_min, t.px_max, t.py_min, t.py_max, t.prim))
        << what;
  }
  EXPECT_EQ(next, compact.small.size()) << what;
  EXPECT_EQ(wide, compact.compact.size()) << what;
}

detail::ScreenPosition Corner(std::int64_t fx, std::int64_t fy, double x, double y, double d,
                              double inv_w) {
  detail::ScreenPosition p;
  p.fixed = {fx, fy};
  p.x = x;
  p.y = y;
  p.d = d;
  p.inv_w = inv_w;
  return p;
}

// Triangles of corners (3 consecutive positions each) of every kind the
// packet must agree on: on-grid ones, slivers, ones spanning the whole
// fixed-point range, repeated and collinear corners, exactly collinear
// unsnapped corners (scalar fallback to the snapped plane), and gradients
// that overflow (no plane at all: zero area).
std::vector<detail::ScreenPosition> SyntheticCorners(std::mt19937_64& rng, int bits, int n) {
  const double unit = 1.0 / static_cast<double>(std::int64_t{1} << bits);
  const std::int64_t limit = detail::kFixedLimit - 1;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<detail::ScreenPosition> out;
  for (int t = 0; t < n; ++t) {
    const int kind = static_cast<int>(rng() % 10);
    const double scale = kind == 0 ? 3.0 : kind == 1 ? 60.0 : 300.0;
    std::array<detail::ScreenPosition, 3> c;
    for (int k = 0; k < 3; ++k) {
      const double x = u(rng) * scale - 10.0, y = u(rng) * scale * 0.6 - 10.0;
      c[k] = Corner(std::llround(x / unit), std::llround(y / unit), x, y, u(rng), 0.5 + u(rng));
    }
    switch (kind) {
      case 2:
        c[2] = c[0];
        break;  // repeated corner: zero area
      case 3:   // sliver: third corner next to the first edge
        c[2].fixed = {c[0].fixed.x + (c[1].fixed.x - c[0].fixed.x) / 2,
                      c[0].fixed.y + (c[1].fixed.y - c[0].fixed.y) / 2 + 1};
        break;
      case 4:  // the whole fixed-point range
        c[0].fixed = {-limit, -limit + static_cast<std::int64_t>(rng() % 1000)};
        c[1].fixed = {limit, static_cast<std::int64_t>(rng() % 1000) - 500};
        c[2].fixed = {static_cast<std::int64_t>(rng() % 1000), limit};
        if (rng() % 2) std::swap(c[1], c[2]);
        break;
      case 5:  // unsnapped corners exactly collinear (y = x), snapped ones not
        for (auto& p : c) p.y = p.x;
        break;
      case 6:    // nearly coincident unsnapped corners: the gradient overflows
      case 7: {  // ... and so does the snapped one (no plane: zero area)
        const double rise = kind == 6 ? 1e200 : 1.7e308;
        c[0].x = c[0].y = 0.0;
        c[1].x = c[2].y = 1e-160;
        c[1].y = c[2].x = 0.0;
        c[0].d = 0.0;
        c[1].d = rise;
        c[2].d = -rise;
        break;
      }
      case 8:  // a plane fine in double whose fast terms pass 2^100 (no fast depth)
        for (auto& p : c) p.d *= 1e35;
        break;
      default:
        break;
    }
    out.insert(out.end(), c.begin(), c.end());
  }
  return out;
}

TEST(RasterPacket, SyntheticCornersMatchScalarSetupOnEveryTarget) {
  const std::vector<std::int64_t> targets = detail::AvailableTargets();
  ASSERT_FALSE(targets.empty());
  std::mt19937_64 rng(20261217);
  std::size_t full_records = 0;  // compact records that need the whole record
  for (const int bits : {4, 8, 12, 16}) {
    for (const int samples : {1, 4, 16}) {
      for (const std::uint32_t cull : std::array<std::uint32_t, 4>{
               kCullNone, kCullBackface, kCullSmall, kCullBackface | kCullSmall}) {
        for (const FrontFace face : {FrontFace::kCcw, FrontFace::kCw}) {
          scene::Scene s = testing::MakeScene(200, 120, Camera90());
          RenderOptions options;
          options.subpixel_bits = bits;
          options.cull = cull | kCullFrustum;
          options.front_face = face;
          detail::SetupContext context =
              detail::MakeSetupContext(s, options, *SamplePattern::Standard(samples));
          const std::vector<detail::ScreenPosition> positions = SyntheticCorners(rng, bits, 203);
          detail::ScreenCorners screen;
          screen.Resize(positions.size());
          for (std::size_t j = 0; j < positions.size(); ++j) screen.Set(j, positions[j]);
          const int n = static_cast<int>(positions.size() / 3);
          detail::SetupBatch scalar;
          for (int t = 0; t < n; ++t) {
            const std::array<std::uint32_t, 3> slot{std::uint32_t(3 * t), std::uint32_t(3 * t + 1),
                                                    std::uint32_t(3 * t + 2)};
            detail::SetupUnclipped(context, screen, slot, static_cast<std::uint32_t>(t),
                                   scalar);
          }
          EXPECT_GT(scalar.counts.rasterized, 0);
          EXPECT_GT(scalar.counts.zero_area, 0);
          for (const bool compact : {false, true}) {
            context.compact = compact;
            context.target = 0;
            detail::SetupBatch reference;  // the scalar setup in this record kind
            for (int t = 0; t < n; ++t) {
              const std::array<std::uint32_t, 3> slot{
                  std::uint32_t(3 * t), std::uint32_t(3 * t + 1), std::uint32_t(3 * t + 2)};
              detail::SetupUnclipped(context, screen, slot, static_cast<std::uint32_t>(t),
                                     reference);
            }
            if (compact) ExpectCompactStandsFor(scalar, reference, context, "synthetic corners");
            if (compact) full_records += reference.triangles.size();
            for (const std::int64_t target : targets) {
              context.target = target;
              const detail::PacketSetup packet_setup = detail::PacketSetupFor(target);
              detail::SetupBatch packet;
              detail::TrianglePacket p;
              for (int t = 0; t < n; ++t) {
                for (int k = 0; k < 3; ++k)
                  p.slot[k][p.size] = static_cast<std::uint32_t>(3 * t + k);
                p.prim[p.size++] = static_cast<std::uint32_t>(t);
                // Packets cut short at random, as clipped triangles cut them.
                if (p.size == detail::kPacketTriangles || rng() % 9 == 0) {
                  packet_setup(context, screen, p, packet);
                  EXPECT_EQ(p.size, 0);
                }
              }
              if (p.size > 0) packet_setup(context, screen, p, packet);
              ExpectSameBatch(reference, packet,
                              hwy::TargetName(target) + std::string(" bits ") +
                                  std::to_string(bits) + " samples " + std::to_string(samples) +
                                  " cull " + std::to_string(cull) + (compact ? " compact" : ""));
            }
          }
        }
      }
    }
  }
  EXPECT_GT(full_records, 0u);
}

// Random triangles in front of a 90-degree camera: pixel-sized to larger
// than the view, slivers, repeated corners, some crossing the near plane or
// far outside the view (clipped between packets), facing both ways.
scene::Mesh RandomScene(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Mesh m;
  for (int t = 0; t < n; ++t) {
    const int kind = static_cast<int>(rng() % 10);
    const double size = kind < 4 ? 0.02 : kind < 7 ? 0.3 : kind == 7 ? 30.0 : 3.0;
    const glm::dvec3 c(u(rng) * 3.0, u(rng) * 2.0, -3.0 + (kind == 9 ? 2.8 : 1.0) * u(rng));
    glm::dvec3 p[3];
    for (glm::dvec3& q : p) q = c + size * glm::dvec3(u(rng), u(rng), 0.3 * u(rng));
    if (kind == 8) p[2] = p[1];                        // zero area
    if (kind == 6) p[2] = 0.5 * (p[0] + p[1]) + 1e-5;  // sliver
    testing::AddTriangle(m, p[0], p[1], p[2]);
  }
  return m;
}

TEST(RasterPacket, IndexRangeMatchesTheScalarLoopOnEveryTarget) {
  std::mt19937_64 rng(77);
  for (const std::size_t n : {0, 1, 7, 16, 33, 1000}) {
    for (const std::size_t num_vertices : {1, 50, 5000}) {
      std::vector<std::uint32_t> ids(n);
      for (std::uint32_t& id : ids) {
        // Mostly valid, some just past the end, some far out of range.
        const int kind = static_cast<int>(rng() % 8);
        id = kind == 0   ? static_cast<std::uint32_t>(num_vertices + rng() % 3)
             : kind == 1 ? 0xFFFFFFFFu - static_cast<std::uint32_t>(rng() % 3)
                         : static_cast<std::uint32_t>(rng() % num_vertices);
      }
      std::uint32_t lo = 0xFFFFFFFFu, hi = 0;
      for (const std::uint32_t id : ids) {
        if (id < num_vertices) lo = std::min(lo, id), hi = std::max(hi, id);
      }
      for (const std::int64_t target : detail::AvailableTargets()) {
        std::uint32_t got_lo = 1, got_hi = 1;
        detail::IndexRange(target, ids.data(), n, num_vertices, got_lo, got_hi);
        EXPECT_EQ(got_lo, lo) << hwy::TargetName(target) << " n " << n;
        EXPECT_EQ(got_hi, hi) << hwy::TargetName(target) << " n " << n;
      }
    }
  }
}

TEST(RasterPacket, SetupTrianglesMatchesScalarOnRandomScenesOnEveryTarget) {
  const std::vector<std::int64_t> targets = detail::AvailableTargets();
  std::mt19937_64 rng(1217);
  const std::string where = "random scene";
  for (const int bits : {4, 8, 12, 16}) {
    for (const DepthFormat depth :
         {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU24, DepthFormat::kU16}) {
      for (const int samples : {1, 4, 16}) {
        const std::uint32_t cull =
            std::array<std::uint32_t, 4>{kCullNone, kCullFrustum, kCullFrustum | kCullBackface,
                                         kCullFrustum | kCullBackface | kCullSmall}[rng() % 4];
        scene::Scene s = testing::MakeScene(320, 180, Camera90());
        // Every other case with its vertices shuffled: batches then read a
        // slot per corner instead of an index window.
        const scene::Mesh mesh = samples == 4 ? ShuffleVertices(RandomScene(rng, 700), rng)
                                              : RandomScene(rng, 700);
        RenderOptions options;
        options.subpixel_bits = bits;
        options.depth = depth;
        options.cull = cull;
        options.front_face = rng() % 2 ? FrontFace::kCcw : FrontFace::kCw;
        detail::SetupContext context =
            detail::MakeSetupContext(s, options, *SamplePattern::Standard(samples));
        const glm::dmat4 mvp = detail::ViewProjection(s, options);
        const auto run = [&](std::int64_t target) {
          context.target = target;
          detail::SetupBatch batch;
          for (std::size_t b = 0; b < mesh.num_triangles(); b += 250) {
            const std::size_t e = std::min(mesh.num_triangles(), b + 250);
            detail::SetupTriangles(context, {&mesh, nullptr, b, e, &where, &mvp}, batch);
          }
          return batch;
        };
        const detail::SetupBatch full = run(0);
        EXPECT_GT(full.counts.clipped, 0);
        EXPECT_GT(full.counts.rasterized, 0);
        for (const bool compact : {false, true}) {
          context.compact = compact;
          const detail::SetupBatch scalar = run(0);
          const std::string what = std::string(" bits ") + std::to_string(bits) + " depth " +
                                   std::string(ToString(depth)) + " samples " +
                                   std::to_string(samples) + (compact ? " compact" : "");
          if (compact) ExpectCompactStandsFor(full, scalar, context, "scalar" + what);
          for (const std::int64_t target : targets) {
            ExpectSameBatch(scalar, run(target), hwy::TargetName(target) + what);
          }
        }
      }
    }
  }
}

}  // namespace
}  // namespace tessera::raster
