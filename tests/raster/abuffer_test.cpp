// The A-buffer (raster.h RasterizeABuffer) against independent oracles: the
// scalar coverage masks (every SIMD target bit for bit), the scalar
// reference z-buffer (opaque scenes), shuffled submission order, sub-sample
// watertightness of shared edges, Carpenter's culling behind a full opaque
// fragment, the bounded pool's overflow, and thread/tile invariance.
#include "raster/detail/abuffer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <random>
#include <vector>

#include "raster/detail/fixed.h"
#include "raster/detail/simd.h"
#include "raster/raster.h"
#include "raster/test_oracle.h"
#include "shade/shade.h"

namespace tessera::raster {
namespace {

constexpr int kPatterns[] = {1, 2, 4, 8, 16, 32, 64};

// n random triangles in front of the camera over `instances` instances; odd
// instances get opacity `alpha`, even ones stay opaque.
scene::Scene RandomSoup(std::uint64_t seed, int n, double size, int side, int instances,
                        float alpha) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Scene s = testing::MakeScene(side, side, testing::Camera90());
  for (int i = 0; i < instances; ++i) {
    scene::Mesh m;
    for (int t = 0; t < n / instances; ++t) {
      const glm::dvec3 c(u(rng) * 4, u(rng) * 4, -5 + 3.5 * u(rng));
      testing::AddTriangle(m, c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                           c + size * glm::dvec3(u(rng), u(rng), u(rng)),
                           c + size * glm::dvec3(u(rng), u(rng), u(rng)));
    }
    testing::AddInstance(s, m, glm::dmat4(1.0));
    s.instances.back().material.opacity = (i % 2 == 1) ? alpha : 1.0f;
    s.instances.back().material.color = glm::vec3(0.2f + 0.15f * i, 0.9f - 0.1f * i, 0.5f);
  }
  return s;
}

RenderOptions ABufferOptions(int samples) {
  RenderOptions o;
  o.method = Method::kABuffer;
  o.samples = samples;
  o.abuffer_budget = 64;
  // The A-buffer evaluates the exact contract; the z-buffer it is held
  // against must too.
  o.precision = Precision::kExact;
  return o;
}

FragmentBuffer Render(const scene::Scene& s, const RenderOptions& o, Stats* stats = nullptr) {
  FragmentBuffer out;
  Stats local;
  RasterizeABuffer(s, o, *SamplePattern::Standard(o.samples), {&out, nullptr},
                   stats ? *stats : local);
  return out;
}

void ExpectSameFragments(const FragmentBuffer& a, const FragmentBuffer& b) {
  ASSERT_EQ(a.first, b.first);
  ASSERT_EQ(a.approximated, b.approximated);
  for (std::size_t i = 0; i < a.fragments.size(); ++i) {
    const Fragment& x = a.fragments[i];
    const Fragment& y = b.fragments[i];
    ASSERT_EQ(std::bit_cast<std::uint32_t>(x.depth), std::bit_cast<std::uint32_t>(y.depth)) << i;
    ASSERT_EQ(x.depth_far, y.depth_far) << i;
    ASSERT_EQ(x.mesh_id, y.mesh_id) << i;
    ASSERT_EQ(x.prim_id, y.prim_id) << i;
    ASSERT_EQ(x.coverage, y.coverage) << i;
    ASSERT_EQ(x.alpha, y.alpha) << i;
    ASSERT_EQ(x.b1, y.b1) << i;
    ASSERT_EQ(x.b2, y.b2) << i;
  }
}

TEST(ABuffer, PatternsOf32And64AreStratifiedOnTheSixteenthGrid) {
  for (int n : {32, 64}) {
    const auto p = SamplePattern::Standard(n);
    ASSERT_TRUE(p.has_value()) << n;
    ASSERT_EQ(p->count(), n);
    std::vector<int> rows(16), cols(16);
    std::vector<glm::dvec2> seen;
    for (const glm::dvec2& o : p->offsets) {
      ASSERT_GE(o.x, 0.0);
      ASSERT_LT(o.x, 1.0);
      ASSERT_EQ(o.x * 16, std::floor(o.x * 16));
      ASSERT_EQ(o.y * 16, std::floor(o.y * 16));
      ++cols[static_cast<int>(o.x * 16)];
      ++rows[static_cast<int>(o.y * 16)];
      ASSERT_EQ(std::count(seen.begin(), seen.end(), o), 0) << "repeated sample";
      seen.push_back(o);
    }
    for (int k = 0; k < 16; ++k) {
      EXPECT_EQ(rows[k], n / 16);
      EXPECT_EQ(cols[k], n / 16);
    }
  }
}

TEST(ABuffer, SimdMasksEqualTheScalarReferenceOnEveryTarget) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<std::int64_t> coord(-3000, 8000);  // 8-bit grid, ~30 px
  for (int n : kPatterns) {
    detail::SetupContext setup;
    setup.subpixel_bits = 8;
    const SamplePattern pattern = *SamplePattern::Standard(n);
    for (const glm::dvec2& o : pattern.offsets) {
      setup.sample_x.push_back(detail::OffsetToFixed(o.x, 8));
      setup.sample_y.push_back(detail::OffsetToFixed(o.y, 8));
    }
    detail::SampleContext context;
    context.width = 64;
    context.subpixel_bits = 8;
    context.sample_x = &setup.sample_x;
    context.sample_y = &setup.sample_y;
    for (std::int64_t target : detail::AvailableTargets()) {
      const detail::MaskKernel kernel = detail::ChooseMaskKernel(target, "test");
      for (int trial = 0; trial < 40; ++trial) {
        std::array<detail::FixedPoint, 3> v;
        for (auto& p : v) p = {coord(rng), coord(rng)};
        if (detail::TwiceSignedArea(v[0], v[1], v[2]) == 0) continue;
        if (detail::TwiceSignedArea(v[0], v[1], v[2]) < 0) std::swap(v[1], v[2]);
        detail::RasterTriangle t;
        t.edges = detail::MakeTriangleEdges(v);
        detail::MaskTable table;
        detail::FillMaskTable(t, context, table);
        std::vector<std::uint64_t> masks(44);
        for (int py = -4; py < 36; ++py) {
          kernel.run({&t, &table, 8, -4, 39, py}, masks.data());
          for (int px = -4; px < 40; ++px) {
            ASSERT_EQ(masks[px + 4], detail::CoverageMaskReference(t, context, px, py))
                << kernel.name << " n=" << n << " pixel " << px << "," << py;
          }
        }
      }
    }
  }
}

TEST(ABuffer, OpaqueOneSampleVisibilityEqualsTheZBuffer) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    scene::Scene s = RandomSoup(seed, 400, 0.8, 48, 3, 1.0f);
    RenderOptions o = ABufferOptions(1);
    VisibilityBuffer z;
    Stats zs;
    RasterizeReference(s, o, SamplePattern::Center(), z, zs);
    const FragmentBuffer f = Render(s, o);
    for (std::size_t p = 0; p < f.num_pixels(); ++p) {
      const std::uint32_t n = f.first[p + 1] - f.first[p];
      ASSERT_LE(n, 1u);
      if (n == 0) {
        EXPECT_EQ(z.mesh_id[p], kNoHit) << p;
        continue;
      }
      const Fragment& fr = f.fragments[f.first[p]];
      EXPECT_EQ(fr.mesh_id, z.mesh_id[p]) << p;
      EXPECT_EQ(fr.prim_id, z.prim_id[p]) << p;
      EXPECT_EQ(fr.depth, z.depth[p]) << p;
      EXPECT_EQ(fr.coverage, 1u);
    }
  }
}

TEST(ABuffer, OpaqueSurfacesPerSampleEqualTheZBufferAtEveryPattern) {
  scene::Scene s = RandomSoup(11, 300, 0.8, 40, 2, 0.5f);
  scene::Scene opaque_only = s;
  opaque_only.instances.erase(opaque_only.instances.begin() + 1);  // the transparent one
  for (int n : kPatterns) {
    RenderOptions o = ABufferOptions(n);
    const SamplePattern pattern = *SamplePattern::Standard(n);
    VisibilityBuffer z, opaque;
    Stats stats;
    RasterizeReference(opaque_only, o, pattern, z, stats);
    FragmentBuffer f;
    RasterizeABuffer(s, o, pattern, {&f, &opaque}, stats);
    ASSERT_EQ(opaque.depth, z.depth) << n;
    ASSERT_EQ(opaque.mesh_id, z.mesh_id) << n;
    ASSERT_EQ(opaque.prim_id, z.prim_id) << n;
  }
}

TEST(ABuffer, ShuffledSubmissionGivesTheIdenticalImage) {
  for (int n : {4, 16, 64}) {
    scene::Scene s = RandomSoup(5, 600, 0.7, 40, 4, 0.4f);
    scene::Scene shuffled = s;
    std::mt19937_64 rng(99);
    for (scene::Mesh& m : shuffled.meshes) {
      std::vector<std::size_t> order(m.num_triangles());
      for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
      std::shuffle(order.begin(), order.end(), rng);
      std::vector<std::uint32_t> indices;
      for (std::size_t t : order) {
        indices.insert(indices.end(), m.indices.begin() + 3 * t, m.indices.begin() + 3 * t + 3);
      }
      m.indices = indices;
    }
    const RenderOptions o = ABufferOptions(n);
    Stats stats;
    const FragmentBuffer a = Render(s, o, &stats);
    ASSERT_EQ(stats.counts.at("abuffer.overflow_pixels"), 0);
    const FragmentBuffer b = Render(shuffled, o);
    int transparent = 0;
    for (const Fragment& f : a.fragments) transparent += f.alpha < 1.0f ? 1 : 0;
    ASSERT_GT(transparent, 100) << "the scene must exercise transparency";
    for (shade::Shading mode : {shade::Shading::kAmbient, shade::Shading::kFlat}) {
      shade::ShadeOptions so;
      so.shading = mode;
      const Image ia = shade::ResolveFragments(a, s, so);
      const Image ib = shade::ResolveFragments(b, shuffled, so);
      ASSERT_EQ(ia.pixels.size(), ib.pixels.size());
      for (std::size_t p = 0; p < ia.pixels.size(); ++p) {
        ASSERT_EQ(ia.pixels[p], ib.pixels[p]) << "pixel " << p << " samples " << n;
      }
    }
  }
}

TEST(ABuffer, AbuttingTrianglesOfOneMeshCoverEverySampleOnce) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  for (int trial = 0; trial < 12; ++trial) {
    for (float alpha : {1.0f, 0.5f}) {
      // A quad split along a random diagonal-ish interior point fan: four
      // triangles sharing the centre, covering the square [-2, 2]² at z = -3.
      scene::Scene s = testing::MakeScene(32, 32, testing::Camera90());
      scene::Mesh m;
      const glm::dvec3 c(u(rng), u(rng), -3.0);
      const glm::dvec3 q[4] = {{-2, -2, -3}, {2, -2, -3}, {2, 2, -3}, {-2, 2, -3}};
      for (int k = 0; k < 4; ++k) testing::AddTriangle(m, q[k], q[(k + 1) % 4], c);
      testing::AddInstance(s, m, glm::dmat4(1.0));
      s.instances.back().material.opacity = alpha;
      const FragmentBuffer f = Render(s, ABufferOptions(64));
      // The square spans ±2/3 of the view: pixels 5..26 lie fully inside.
      for (int y = 6; y < 26; ++y) {
        for (int x = 6; x < 26; ++x) {
          const std::size_t p = f.PixelIndex(x, y);
          std::uint64_t all = 0;
          int bits = 0;
          for (std::uint32_t i = f.first[p]; i < f.first[p + 1]; ++i) {
            all |= f.fragments[i].coverage;
            bits += std::popcount(f.fragments[i].coverage);
          }
          ASSERT_EQ(all, f.FullMask()) << "gap at " << x << "," << y;
          ASSERT_EQ(bits, 64) << "double coverage at " << x << "," << y;
        }
      }
    }
  }
}

TEST(ABuffer, FullOpaqueFragmentCullsDeeperFragments) {
  // Unit level: Carpenter's rule in the list.
  std::vector<Fragment> slots(9);
  detail::PixelList list{slots.data(), 0, false};
  detail::ListCounts counts;
  const DepthFormat fmt = DepthFormat::kF32;  // smaller is nearer
  for (int k = 0; k < 4; ++k) {
    Fragment f;
    f.depth = f.depth_far = 0.6f + 0.1f * k;
    f.mesh_id = 1;
    f.prim_id = k;
    f.coverage = 0xF0F0;
    f.alpha = 0.5f;
    detail::InsertFragment(fmt, 8, 0xFFFF, f, list, counts);
  }
  ASSERT_EQ(list.count, 4);
  Fragment wall;
  wall.depth = 0.5f;
  wall.depth_far = 0.65f;
  wall.mesh_id = 0;
  wall.prim_id = 0;
  wall.coverage = 0xFFFF;
  detail::InsertFragment(fmt, 8, 0xFFFF, wall, list, counts);
  // The fragments starting at 0.7, 0.8, 0.9 lie behind the wall everywhere;
  // the one at 0.6 may show where the wall is farther.
  ASSERT_EQ(list.count, 2);
  EXPECT_EQ(counts.culled, 3);
  EXPECT_EQ(slots[0].mesh_id, 0u);
  EXPECT_EQ(slots[1].prim_id, 0u);

  // Frame level: an opaque wall in front of transparent and opaque layers.
  scene::Scene s = testing::MakeScene(16, 16, testing::Camera90());
  for (double z : {-2.0, -4.0, -6.0, -8.0}) {
    scene::Mesh m;
    testing::AddTriangle(m, {-20, -20, z}, {20, -20, z}, {0, 20, z});
    testing::AddInstance(s, m, glm::dmat4(1.0));
    s.instances.back().material.opacity = z == -2.0 ? 1.0f : 0.5f;
  }
  const FragmentBuffer f = Render(s, ABufferOptions(16));
  for (std::size_t p = 0; p < f.num_pixels(); ++p) {
    ASSERT_EQ(f.first[p + 1] - f.first[p], 1u) << p;
    EXPECT_EQ(f.fragments[f.first[p]].mesh_id, 0u);
  }
}

TEST(ABuffer, ThousandLayersStayWithinBudgetAndReportTheApproximation) {
  scene::Scene s = testing::MakeScene(4, 4, testing::Camera90());
  scene::Mesh m;
  for (int k = 0; k < 1000; ++k) {
    const double z = -1.0 - 0.007 * k;
    // Triangles around the view axis spanning screen [1, 3]²: every layer
    // reaches the four centre pixels.
    testing::AddTriangle(m, {-0.5 * -z, -0.5 * -z, z}, {0.5 * -z, -0.5 * -z, z},
                         {0.0, 0.5 * -z, z});
  }
  testing::AddInstance(s, m, glm::dmat4(1.0));
  s.instances.back().material.opacity = 0.01f;
  RenderOptions o = ABufferOptions(16);
  o.abuffer_budget = 8;
  Stats stats;
  const FragmentBuffer f = Render(s, o, &stats);
  int approximated = 0;
  for (std::size_t p = 0; p < f.num_pixels(); ++p) {
    ASSERT_LE(f.first[p + 1] - f.first[p], 8u);
    approximated += f.approximated[p];
  }
  EXPECT_GT(approximated, 0);
  EXPECT_EQ(stats.counts.at("abuffer.overflow_pixels"), approximated);
  EXPECT_GE(stats.counts.at("abuffer.merged"), 1000 - 8);
  EXPECT_LE(stats.counts.at("abuffer.memory.worst_pixel_bytes"),
            static_cast<std::int64_t>(8 * sizeof(Fragment) + 8));
  // The merged layers keep the opacity of the stack: 1 - 0.99^1000 ≈ 1.
  const std::size_t centre = f.PixelIndex(2, 2);
  ASSERT_GT(f.first[centre + 1], f.first[centre]);
  double transmit = 1.0;
  for (std::uint32_t i = f.first[centre]; i < f.first[centre + 1]; ++i) {
    transmit *= 1.0 - f.fragments[i].alpha;
  }
  EXPECT_NEAR(transmit, std::pow(0.99, 1000), 1e-3);
}

TEST(ABuffer, IdenticalForEveryThreadCountTileSizeAndIsa) {
  scene::Scene s = RandomSoup(21, 800, 0.6, 72, 4, 0.3f);
  RenderOptions o = ABufferOptions(16);
  o.threads = 1;
  o.tile_px = 64;
  o.isa = Isa::kScalar;
  const FragmentBuffer base = Render(s, o);
  for (int threads : {1, 2, 3}) {
    for (int tile : {8, 16, 64, 128}) {
      o.threads = threads;
      o.tile_px = tile;
      o.isa = Isa::kAuto;
      ExpectSameFragments(base, Render(s, o));
    }
  }
}

TEST(ABuffer, RejectsBadInput) {
  scene::Scene s = RandomSoup(1, 10, 0.5, 8, 1, 1.0f);
  RenderOptions o = ABufferOptions(4);
  o.abuffer_budget = 0;
  EXPECT_THROW(Render(s, o), Error);
  o = ABufferOptions(4);
  s.instances[0].material.opacity = 1.5f;
  EXPECT_THROW(Render(s, o), Error);
  s.instances[0].material.opacity = 1.0f;
  SamplePattern many;
  for (int k = 0; k < 65; ++k) many.offsets.emplace_back((k % 16) / 16.0, (k / 16) / 16.0);
  FragmentBuffer f;
  Stats stats;
  EXPECT_THROW(RasterizeABuffer(s, o, many, {&f, nullptr}, stats), Error);
  EXPECT_THROW(RasterizeABuffer(s, o, *SamplePattern::Standard(4), {nullptr, nullptr}, stats),
               Error);
}

}  // namespace
}  // namespace tessera::raster
