// The reference rasterizer's contract: culling counters per fate (both
// front-face windings), depth formats and ties, option validation, and
// invariances (culling shortcuts never change the image, samples are
// independent, output is deterministic).
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "raster/raster.h"
#include "raster/test_oracle.h"

namespace tessera::raster {
namespace {

using testing::CameraRays;

// A triangle given by screen positions (pixels, y down) at view depth w.
void AddScreenTriangle(scene::Mesh& m, const CameraRays& cam, glm::dvec2 a, glm::dvec2 b,
                       glm::dvec2 c, double w) {
  testing::AddTriangle(m, cam.ScreenToWorld(a, w), cam.ScreenToWorld(b, w),
                       cam.ScreenToWorld(c, w));
}

struct CullScene {
  scene::Scene scene;
  int front = 0, back = 0, outside = 0, behind = 0, zero_area = 0, small = 0;
  int front_crossing_near = 0;
};

// Known numbers of triangles per fate. On screen (y down) the vertex order
// a, b, c with b to the right of a and c below is clockwise as displayed.
CullScene MakeCullScene() {
  CullScene cs;
  cs.scene = testing::MakeScene(64, 48, testing::Camera90(50.0));
  const CameraRays cam(cs.scene);
  scene::Mesh m;
  for (int i = 0; i < 4; ++i, ++cs.front) {  // counter-clockwise on screen: front
    const double x = 4 + 12 * i;
    AddScreenTriangle(m, cam, {x, 4}, {x + 3, 20}, {x + 9, 6}, 3.0 + i);
  }
  for (int i = 0; i < 3; ++i, ++cs.back) {  // clockwise: back
    const double x = 4 + 12 * i;
    AddScreenTriangle(m, cam, {x, 26}, {x + 9, 28}, {x + 3, 40}, 3.0 + i);
  }
  for (int i = 0; i < 3; ++i, ++cs.outside) {  // left of the view
    AddScreenTriangle(m, cam, {-90.0 - i, 5}, {-70, 30}, {-40, 8}, 4.0);
  }
  for (int i = 0; i < 2; ++i, ++cs.behind) {  // behind the eye
    testing::AddTriangle(m, {-1, 0, 2 + i}, {1, 0, 2}, {0, 1, 3});
  }
  // Zero area: a repeated vertex, and three collinear points.
  testing::AddTriangle(m, {0, 0, -3}, {1, 1, -3}, {1, 1, -3});
  testing::AddTriangle(m, {0, 0, -3}, {1, 1, -3}, {2, 2, -3});
  cs.zero_area = 2;
  // Small: inside pixel (50, 30), away from its only (centre) sample.
  AddScreenTriangle(m, cam, {50.1, 30.1}, {50.1, 30.3}, {50.3, 30.1}, 5.0);
  AddScreenTriangle(m, cam, {52.6, 33.6}, {52.6, 33.9}, {52.9, 33.6}, 5.0);
  cs.small = 2;
  // Tiny but around a sample: rasterized.
  AddScreenTriangle(m, cam, {58.4, 40.4}, {58.45, 40.7}, {58.7, 40.45}, 5.0);
  ++cs.front;
  // Crossing the near plane, front-facing: w from 0.3 to 5.
  testing::AddTriangle(m, cam.ScreenToWorld({56, 8}, 5.0), cam.ScreenToWorld({40, 20}, 0.3),
                       cam.ScreenToWorld({60, 20}, 5.0));
  cs.front_crossing_near = 1;
  testing::AddInstance(cs.scene, m, glm::dmat4(1.0));
  return cs;
}

Stats Render(const scene::Scene& s, const RenderOptions& options, VisibilityBuffer& vis) {
  Stats stats;
  RasterizeReference(s, options, SamplePattern::Center(), vis, stats);
  return stats;
}

void ExpectFatesSumToInput(Stats& stats) {
  EXPECT_EQ(stats.counts["triangles.input"],
            stats.counts["triangles.culled.frustum"] + stats.counts["triangles.culled.backface"] +
                stats.counts["triangles.culled.zero_area"] +
                stats.counts["triangles.culled.small"] + stats.counts["triangles.rasterized"]);
}

TEST(Raster, CullCountersByFate) {
  const CullScene cs = MakeCullScene();
  const int total = static_cast<int>(cs.scene.meshes[0].num_triangles());
  RenderOptions options;
  options.cull = kCullFrustum | kCullBackface | kCullSmall;
  VisibilityBuffer vis;
  Stats stats = Render(cs.scene, options, vis);
  EXPECT_EQ(stats.counts["triangles.input"], total);
  EXPECT_EQ(stats.counts["triangles.culled.frustum"], cs.outside + cs.behind);
  EXPECT_EQ(stats.counts["triangles.culled.backface"], cs.back);
  EXPECT_EQ(stats.counts["triangles.culled.zero_area"], cs.zero_area);
  EXPECT_EQ(stats.counts["triangles.culled.small"], cs.small);
  EXPECT_EQ(stats.counts["triangles.rasterized"], cs.front + cs.front_crossing_near);
  EXPECT_EQ(stats.counts["triangles.clipped"], cs.front_crossing_near);
  EXPECT_GT(stats.counts["samples.written"], 0);
  EXPECT_EQ(stats.info["engine"], "reference");
  EXPECT_EQ(stats.info["isa"], "scalar");
  for (const char* key : {"raster.vertex", "raster.frontend", "raster.backend"}) {
    EXPECT_EQ(stats.timings_ms.count(key), 1u) << key;
  }
  ExpectFatesSumToInput(stats);

  // Clockwise front faces: the roles of front and back swap.
  options.front_face = FrontFace::kCw;
  stats = Render(cs.scene, options, vis);
  // The small triangles are counter-clockwise, so now back faces: backface
  // culling comes before the small-triangle test.
  EXPECT_EQ(stats.counts["triangles.culled.backface"],
            cs.front + cs.front_crossing_near + cs.small);
  EXPECT_EQ(stats.counts["triangles.rasterized"], cs.back);
  EXPECT_EQ(stats.counts["triangles.culled.small"], 0);
  ExpectFatesSumToInput(stats);
}

TEST(Raster, WithoutCullFlagsOnlyTheUnrasterizableAreCulled) {
  const CullScene cs = MakeCullScene();
  RenderOptions options;
  options.cull = kCullNone;
  VisibilityBuffer vis;
  Stats stats = Render(cs.scene, options, vis);
  // Behind the eye is clipped to nothing (counted as frustum); the rest that
  // has area reaches the sample loop.
  EXPECT_EQ(stats.counts["triangles.culled.frustum"], cs.behind);
  EXPECT_EQ(stats.counts["triangles.clipped"], cs.behind + cs.front_crossing_near);
  EXPECT_EQ(stats.counts["triangles.culled.backface"], 0);
  EXPECT_EQ(stats.counts["triangles.culled.small"], 0);
  EXPECT_EQ(stats.counts["triangles.culled.zero_area"], cs.zero_area);
  EXPECT_EQ(stats.counts["triangles.rasterized"],
            cs.front + cs.back + cs.outside + cs.small + cs.front_crossing_near);
  ExpectFatesSumToInput(stats);
}

void ExpectSameVisibility(const VisibilityBuffer& a, const VisibilityBuffer& b) {
  ASSERT_EQ(a.num_samples(), b.num_samples());
  for (std::size_t i = 0; i < a.num_samples(); ++i) {
    ASSERT_EQ(a.mesh_id[i], b.mesh_id[i]) << i;
    ASSERT_EQ(a.prim_id[i], b.prim_id[i]) << i;
    ASSERT_EQ(a.depth[i], b.depth[i]) << i;
  }
  // The z-buffer stores no barycentrics (shading derives them).
  EXPECT_FALSE(a.has_barycentrics());
  EXPECT_FALSE(b.has_barycentrics());
}

// Random soup of triangles around the view, some crossing its borders, the
// near plane or the far plane.
scene::Scene RandomSoup(std::uint64_t seed, int n) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Scene s = testing::MakeScene(72, 40, testing::Camera90(50.0));
  scene::Mesh m;
  for (int t = 0; t < n; ++t) {
    const glm::dvec3 c(u(rng) * 8, u(rng) * 5, -6 + 5.5 * u(rng));
    testing::AddTriangle(m, c + 2.0 * glm::dvec3(u(rng), u(rng), u(rng)),
                         c + 2.0 * glm::dvec3(u(rng), u(rng), u(rng)),
                         c + 2.0 * glm::dvec3(u(rng), u(rng), u(rng)));
  }
  testing::AddInstance(s, m, glm::dmat4(1.0));
  s.camera.far = 9.0;
  return s;
}

TEST(Raster, FrustumAndSmallCullingNeverChangeTheImage) {
  for (std::uint64_t seed : {5u, 6u}) {
    const scene::Scene s = RandomSoup(seed, 400);
    RenderOptions options;
    options.cull = kCullNone;
    VisibilityBuffer reference;
    Stats stats;
    RasterizeReference(s, options, testing::FourSamples(), reference, stats);
    EXPECT_GT(stats.counts["triangles.clipped"], 0);
    for (std::uint32_t cull : {std::uint32_t{kCullFrustum}, std::uint32_t{kCullSmall},
                               std::uint32_t{kCullFrustum | kCullSmall}}) {
      options.cull = cull;
      VisibilityBuffer culled;
      Stats culled_stats;
      RasterizeReference(s, options, testing::FourSamples(), culled, culled_stats);
      ExpectSameVisibility(reference, culled);
      EXPECT_EQ(culled_stats.counts["samples.written"], stats.counts["samples.written"]);
    }
  }
}

TEST(Raster, SamplesOfAPatternAreIndependent) {
  // A four-sample render equals four one-sample renders at those offsets.
  const scene::Scene s = RandomSoup(9, 200);
  RenderOptions options;
  const SamplePattern four = testing::FourSamples();
  VisibilityBuffer all;
  Stats stats;
  RasterizeReference(s, options, four, all, stats);
  for (int k = 0; k < four.count(); ++k) {
    VisibilityBuffer one;
    Stats one_stats;
    RasterizeReference(s, options, SamplePattern{{four.offsets[k]}}, one, one_stats);
    for (int y = 0; y < s.height; ++y) {
      for (int x = 0; x < s.width; ++x) {
        const std::size_t i = all.Index(x, y, k), j = one.Index(x, y, 0);
        ASSERT_EQ(all.prim_id[i], one.prim_id[j]);
        ASSERT_EQ(all.depth[i], one.depth[j]);
        ASSERT_EQ(all.mesh_id[i], one.mesh_id[j]);
      }
    }
  }
}

TEST(Raster, OutputIsDeterministic) {
  const scene::Scene s = RandomSoup(12, 300);
  RenderOptions options;
  options.depth = DepthFormat::kU24;
  VisibilityBuffer a, b;
  Stats sa, sb;
  RasterizeReference(s, options, testing::FourSamples(), a, sa);
  RasterizeReference(s, options, testing::FourSamples(), b, sb);
  ExpectSameVisibility(a, b);
  EXPECT_EQ(sa.counts, sb.counts);
}

// Well separated, slightly tilted quads at distinct depths, in random order.
scene::Scene SeparatedPlanes(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Scene s = testing::MakeScene(64, 48, testing::Camera90(50.0));
  s.camera.near = 0.1;
  s.camera.far = 100.0;
  std::vector<double> depths = {2, 3.5, 5, 7, 9, 12, 16, 20};
  std::shuffle(depths.begin(), depths.end(), rng);
  for (double w : depths) {
    scene::Mesh m;
    const glm::dvec3 c(u(rng) * w * 0.5, u(rng) * w * 0.5, -w);
    const glm::dvec3 du(w * 0.6, 0, 0.1 * w * u(rng)), dv(0, w * 0.6, 0.1 * w * u(rng));
    testing::AddTriangle(m, c - du - dv, c + du - dv, c + du + dv);
    testing::AddTriangle(m, c - du - dv, c + du + dv, c - du + dv);
    testing::AddInstance(s, m, glm::dmat4(1.0));
  }
  return s;
}

TEST(Raster, DepthFormatsAgreeOnSeparatedSurfaces) {
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    const scene::Scene s = SeparatedPlanes(seed);
    RenderOptions options;
    options.cull = kCullNone;
    VisibilityBuffer reversed;
    Render(s, options, reversed);
    int covered = 0;
    for (std::uint32_t id : reversed.mesh_id) covered += id != kNoHit;
    EXPECT_GT(covered, 64 * 48 / 2);
    for (DepthFormat f : {DepthFormat::kF32, DepthFormat::kU24, DepthFormat::kU16}) {
      options.depth = f;
      VisibilityBuffer other;
      Render(s, options, other);
      EXPECT_EQ(other.mesh_id, reversed.mesh_id) << ToString(f);
      EXPECT_EQ(other.prim_id, reversed.prim_id) << ToString(f);
    }
  }
}

TEST(Raster, DepthTiesKeepTheEarlierTriangle) {
  scene::Scene s = testing::MakeScene(48, 32, testing::Camera90(50.0));
  scene::Mesh m;
  testing::AddTriangle(m, {-3, -2, -4}, {3, -1, -6}, {0, 3, -5});
  testing::AddTriangle(m, {-3, -2, -4}, {3, -1, -6}, {0, 3, -5});  // prim 1 == prim 0
  testing::AddInstance(s, m, glm::dmat4(1.0));
  testing::AddInstance(s, m, glm::dmat4(1.0));  // mesh 1 == mesh 0
  for (DepthFormat f : {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU24,
                        DepthFormat::kU16}) {
    RenderOptions options;
    options.depth = f;
    VisibilityBuffer vis;
    Stats stats = Render(s, options, vis);
    int covered = 0;
    for (std::size_t i = 0; i < vis.num_samples(); ++i) {
      if (vis.mesh_id[i] == kNoHit) continue;
      ++covered;
      ASSERT_EQ(vis.mesh_id[i], 0u) << ToString(f);
      ASSERT_EQ(vis.prim_id[i], 0u) << ToString(f);
    }
    EXPECT_GT(covered, 100);
    EXPECT_EQ(stats.counts["samples.written"], covered) << "the copies must never pass";
  }
}

TEST(Raster, U16QuantizationTieKeepsTheEarlierSurface) {
  // Two fronto-parallel quads 1e-4 apart at w = 10, the farther submitted
  // first. u16 stores both at the same level, so the farther one stays;
  // f32-reversed resolves them and the nearer one wins.
  scene::Scene s = testing::MakeScene(32, 24, testing::Camera90(50.0));
  s.camera.near = 0.1;
  s.camera.far = 100.0;
  // Pick w_near well inside a quantization level (the 1e-4 step moves d by
  // about 1e-7, 0.007 levels), so rounding cannot split the two.
  double w_near = 0.0;
  for (double w = 10.0; w < 11.0 && w_near == 0.0; w += 0.01) {
    const double level = WindowDepth(DepthFormat::kU16, 0.1, 100.0, w) * 65535.0;
    if (std::abs(level - std::nearbyint(level)) < 0.3) w_near = w;
  }
  ASSERT_GT(w_near, 0.0);
  const double w_far = w_near + 1e-4;
  ASSERT_EQ(StoreDepth(DepthFormat::kU16, WindowDepth(DepthFormat::kU16, 0.1, 100.0, w_far)),
            StoreDepth(DepthFormat::kU16, WindowDepth(DepthFormat::kU16, 0.1, 100.0, w_near)));
  for (double w : {w_far, w_near}) {
    scene::Mesh m;
    const double r = 2.0 * w;  // beyond the view (|x| <= w·4/3 at depth w)
    testing::AddTriangle(m, {-r, -r, -w}, {r, -r, -w}, {r, r, -w});
    testing::AddTriangle(m, {-r, -r, -w}, {r, r, -w}, {-r, r, -w});
    testing::AddInstance(s, m, glm::dmat4(1.0));
  }
  RenderOptions options;
  VisibilityBuffer vis;
  for (DepthFormat f : {DepthFormat::kU16, DepthFormat::kF32Reversed}) {
    options.depth = f;
    Render(s, options, vis);
    const std::uint32_t expected = f == DepthFormat::kU16 ? 0u : 1u;
    for (std::uint32_t id : vis.mesh_id) ASSERT_EQ(id, expected) << ToString(f);
  }
}

void ExpectError(const scene::Scene& s, const RenderOptions& options,
                 const SamplePattern& pattern, const std::string& needle) {
  VisibilityBuffer vis;
  Stats stats;
  try {
    RasterizeReference(s, options, pattern, vis, stats);
    ADD_FAILURE() << "no error; expected one mentioning '" << needle << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Raster, RejectsBadOptionsAndInput) {
  scene::Scene s = testing::MakeScene(64, 48, testing::Camera90(50.0));
  s.source = "bad.json";
  scene::Mesh m;
  testing::AddTriangle(m, {-1, -1, -3}, {1, -1, -3}, {0, 1, -3});
  testing::AddInstance(s, m, glm::dmat4(1.0));
  RenderOptions options;
  const SamplePattern center = SamplePattern::Center();
  options.subpixel_bits = 6;
  ExpectError(s, options, center, "subpixel_bits");
  options.subpixel_bits = 16;
  scene::Scene wide = s;
  wide.width = 16384;  // 2^14 - 1 is the limit at 16 bits
  ExpectError(wide, options, center, "fixed-point range");
  wide.width = 16383;
  wide.height = 1;
  VisibilityBuffer vis;
  Stats stats;
  EXPECT_NO_THROW(RasterizeReference(wide, options, center, vis, stats));
  options.subpixel_bits = 8;
  ExpectError(s, options, SamplePattern{{glm::dvec2(0.3, 0.5)}}, "1/16");
  ExpectError(s, options, SamplePattern{}, "no samples");

  scene::Scene bad_index = s;
  bad_index.meshes[0].indices[1] = 7;
  ExpectError(bad_index, options, center, "bad.json: instance 0: triangle 0 uses vertex 7");
  scene::Scene bad_mesh = s;
  bad_mesh.instances[0].mesh = 3;
  ExpectError(bad_mesh, options, center, "uses mesh 3");
  scene::Scene nan = s;
  nan.meshes[0].y[2] = std::numeric_limits<float>::quiet_NaN();
  ExpectError(nan, options, center, "not finite");
  scene::Scene bad_camera = s;
  bad_camera.camera.near = 0.0;
  ExpectError(bad_camera, options, center, "near");
}

TEST(Raster, UnusedNonFiniteVertexIsHarmless) {
  scene::Scene s = testing::MakeScene(32, 24, testing::Camera90(50.0));
  scene::Mesh m;
  testing::AddTriangle(m, {-1, -1, -3}, {1, -1, -3}, {0, 1, -3});
  m.x.push_back(std::numeric_limits<float>::infinity());
  m.y.push_back(0.0f);
  m.z.push_back(0.0f);
  testing::AddInstance(s, m, glm::dmat4(1.0));
  VisibilityBuffer vis;
  EXPECT_EQ(Render(s, RenderOptions{}, vis).counts["triangles.rasterized"], 1);
}

}  // namespace
}  // namespace tessera::raster
