// Painter's algorithm against the scalar z-buffer, sample by sample: random
// overlapping and interpenetrating triangles, a cyclic overlap, meshes, and
// degenerate input. Every mismatch must be explained (edge or depth tie);
// where nothing is ambiguous the buffers must be identical bit for bit.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "visibility/method_check.h"

namespace tessera {
namespace {

using test::CheckAgainstZBuffer;
using test::ExpectExplained;
using test::RandomScenes;

RenderOptions Painter() {
  RenderOptions o;
  o.method = Method::kPainter;
  return o;
}

test::RandomSceneCase RandomCase() {
  test::RandomSceneCase c;
  c.name = "Painter";
  c.options = [](std::uint64_t seed) {
    RenderOptions o = Painter();
    o.samples = seed % 2 ? 1 : 4;
    o.depth = seed % 3 == 0 ? DepthFormat::kU24 : DepthFormat::kF32Reversed;
    return o;
  };
  c.expect = [](const test::MethodCheck& check, const std::string& what) {
    ExpectExplained(check, what);
    // The mismatches are a thin minority: edges and tie lines only.
    EXPECT_GT(check.report.agree, check.report.samples * 9 / 10) << test::Describe(check.report);
  };
  return c;
}

INSTANTIATE_TEST_SUITE_P(Painter, RandomScenes, ::testing::Values(RandomCase()),
                         test::RandomSceneName);

TEST(Painter, InterpenetratingPairIsCutAndExact) {
  // Two triangles crossing each other along a line through the image centre.
  scene::Scene scene = test::OriginScene(64, 48);
  test::AddTriangles(scene, {{-1.0, -0.8, -3.5}, {1.0, -0.8, -2.5}, {0.0, 0.9, -3.0},
                             {-1.0, 0.7, -2.5}, {1.0, 0.7, -3.5}, {0.1, -0.9, -3.0}});
  const test::MethodCheck check = CheckAgainstZBuffer(scene, Painter());
  ExpectExplained(check, "interpenetrating pair");
  EXPECT_GE(check.method.stats.counts.at("painter.splits"), 1);
  EXPECT_EQ(check.method.stats.counts.at("painter.unresolved"), 0);
}

TEST(Painter, CyclicOverlapOfThreeTrianglesIsResolved) {
  // Three bars along the sides of a triangle, each rising towards the camera
  // from its wide start to its tip. Where bar k's tip crosses the start of
  // bar k+1, bar k is in front: A over B over C over A, a cycle of depth
  // order without interpenetration, which only a cut can paint.
  scene::Scene scene = test::OriginScene(80, 80);
  std::vector<glm::dvec3> points;
  std::array<glm::dvec2, 3> corner;
  for (int k = 0; k < 3; ++k) {
    const double a = 2.0 * std::numbers::pi * k / 3.0 + 0.3;
    corner[k] = glm::dvec2(std::cos(a), std::sin(a));
  }
  for (int k = 0; k < 3; ++k) {
    const glm::dvec2 from = corner[k], to = corner[(k + 1) % 3];
    const glm::dvec2 u = glm::normalize(to - from), side(-u.y, u.x);
    const glm::dvec2 start = from - 0.25 * u, tip = to + 0.25 * u;
    points.push_back({start.x + 0.15 * side.x, start.y + 0.15 * side.y, -4.2});
    points.push_back({start.x - 0.15 * side.x, start.y - 0.15 * side.y, -4.2});
    points.push_back({tip.x, tip.y, -3.8});
  }
  test::AddTriangles(scene, points);
  const test::MethodCheck check = CheckAgainstZBuffer(scene, Painter());
  ExpectExplained(check, "cyclic overlap");
  // Broken by a cut: a bar crosses another's plane, found either as a cycle
  // on the stack or directly by the plane tests.
  EXPECT_GE(check.method.stats.counts.at("painter.splits"), 1);
  EXPECT_EQ(check.method.stats.counts.at("painter.unresolved"), 0);
  // Each bar is seen in front somewhere: the cycle is real.
  std::array<int, 3> seen{};
  for (std::uint32_t prim : check.zbuffer.visibility.prim_id) {
    if (prim < 3) ++seen[prim];
  }
  for (int k = 0; k < 3; ++k) EXPECT_GT(seen[k], 0);
}

// `count` triangles one behind the other (`spacing` apart from z = -2),
// each shifted right a little and submitted front to back; corner k of each
// moves `tilt[k]` in z (0: screen-facing).
scene::Scene Layers(int count, double spacing, const glm::dvec3& tilt) {
  scene::Scene scene = test::OriginScene(64, 48);
  std::vector<glm::dvec3> points;
  for (int k = 0; k < count; ++k) {
    const double z = -2.0 - spacing * k;
    const double o = 0.1 * k;
    points.insert(points.end(), {{-0.9 + o, -0.6, z + tilt[0]},
                                 {0.5 + o, -0.5, z + tilt[1]},
                                 {-0.2 + o, 0.7, z + tilt[2]}});
  }
  test::AddTriangles(scene, points);
  return scene;
}

TEST(Painter, DisjointLayersMatchTheZBufferBitForBit) {
  // Non-intersecting screen-facing triangles at distinct depths, submitted
  // front to back: the painter must reverse the order and then write exactly
  // what the z-buffer writes, sample for sample.
  const scene::Scene scene = Layers(6, 0.3, {0.0, 0.0, 0.0});
  for (int samples : {1, 4}) {
    RenderOptions o = Painter();
    o.samples = samples;
    const test::MethodCheck check = CheckAgainstZBuffer(scene, o);
    EXPECT_EQ(check.identical, check.report.samples) << test::Describe(check.report);
  }
}

TEST(ObjectSpace, MethodsFollowTheFramesPrecisionContract) {
  // Tilted layers that do not cross, so nothing is ambiguous: each method
  // must write exactly what the z-buffer of the same contract writes, and
  // the two contracts must differ in some depth (else the test would not
  // tell them apart).
  const scene::Scene scene = Layers(5, 0.4, {-0.13, 0.11, 0.05});
  for (const Method method : {Method::kPainter, Method::kBsp, Method::kWarnock}) {
    std::vector<float> depths[2];
    for (const Precision precision : {Precision::kFast, Precision::kExact}) {
      SCOPED_TRACE(std::string(ToString(method)) + " " + std::string(ToString(precision)));
      RenderOptions o;
      o.method = method;
      o.precision = precision;
      o.samples = 4;
      const test::MethodCheck check = CheckAgainstZBuffer(scene, o);
      EXPECT_EQ(check.identical, check.report.samples) << test::Describe(check.report);
      const auto& d = check.method.visibility.depth;
      depths[precision == Precision::kFast ? 0 : 1].assign(d.begin(), d.end());
    }
    std::size_t differ = 0;
    for (std::size_t i = 0; i < depths[0].size(); ++i) differ += depths[0][i] != depths[1][i];
    EXPECT_GT(differ, 100u) << ToString(method);
  }
}

TEST(Painter, ClosedMeshesAreExplained) {
  scene::Scene scene = test::MakeScene(96, 72, {0.3, 0.5, 3.0}, {0.0, 0.0, 0.0});
  test::AddInstance(scene, test::UvSphere(10, 16, 0.8));
  glm::dmat4 shifted(1.0);
  shifted[3] = glm::dvec4(0.6, 0.1, -0.4, 1.0);
  test::AddInstance(scene, test::UvSphere(8, 12, 0.7), shifted);  // the two intersect
  for (std::uint32_t cull : {std::uint32_t{kCullFrustum}, kCullFrustum | kCullBackface}) {
    RenderOptions o = Painter();
    o.cull = cull;
    const test::MethodCheck check = CheckAgainstZBuffer(scene, o);
    ExpectExplained(check, "spheres, cull " + CullToString(cull));
  }
}

TEST(Painter, DegenerateInputIsHandled) {
  scene::Scene scene = test::OriginScene(48, 36);
  test::AddTriangles(scene, {
                                // zero-area (collinear) and a repeated vertex
                                {-0.5, 0.0, -3.0}, {0.0, 0.0, -3.0}, {0.5, 0.0, -3.0},
                                {0.2, 0.2, -2.0}, {0.2, 0.2, -2.0}, {0.4, 0.5, -2.5},
                                // two coplanar overlapping triangles
                                {-0.8, -0.6, -3.0}, {0.6, -0.6, -3.0}, {-0.1, 0.6, -3.0},
                                {-0.6, -0.5, -3.0}, {0.8, -0.4, -3.0}, {0.1, 0.7, -3.0},
                                // edge-on: its plane passes through the eye
                                {0.0, -0.5, -2.0}, {0.0, 0.5, -2.0}, {0.0, 0.0, -4.0},
                                // sharing an edge with the first coplanar one, tilted
                                {-0.8, -0.6, -3.0}, {0.6, -0.6, -3.0}, {0.0, -0.9, -2.5},
                            });
  const test::MethodCheck check = CheckAgainstZBuffer(scene, Painter());
  ExpectExplained(check, "degenerate");
}

TEST(Painter, CrossingTheNearPlaneIsExplained) {
  scene::Scene scene = test::OriginScene(64, 48);
  test::AddTriangles(scene, {{-0.5, -0.5, 0.5}, {0.5, -0.4, -3.0}, {0.0, 0.6, -3.0},
                             {-0.8, 0.3, -2.0}, {0.8, 0.2, -2.2}, {0.0, -0.7, -2.1}});
  const test::MethodCheck check = CheckAgainstZBuffer(scene, Painter());
  ExpectExplained(check, "near crossing");
}

// Thin interpenetrating legs (the generator's sticks: near-parallel faces
// at the joints, legs crossing at the centre) make many cycles; every one is
// resolved, and both the z-buffer and the Embree truth agree but for
// explained samples. Before: 53-89 cycles unresolved per scene and up to 72
// unexplained samples, all from cycles whose pieces share no sample.
TEST(Painter, ThinInterpenetratingSticksLeaveNoCycleUnresolved) {
  std::int64_t reordered = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    scene::Scene scene = test::MakeScene(320, 180, {0.9, 1.0, 1.3}, {0.0, 0.05, 0.0});
    scene.camera.near = 0.05;
    test::AddInstance(scene, scene::Generate({"sticks", 576, seed}));
    RenderOptions o = Painter();
    // 16 samples in u24 (seeds 1 and 7) make the cycles that only ordering
    // a pair by its samples resolves.
    o.samples = seed % 3 == 0 ? 4 : seed % 6 == 1 ? 16 : 1;
    o.depth = o.samples == 16 ? DepthFormat::kU24 : DepthFormat::kF32Reversed;
    const test::MethodCheck check = CheckAgainstZBuffer(scene, o);
    ExpectExplained(check, "sticks");
    EXPECT_GT(check.method.stats.counts.at("painter.cycles"), 0);
    EXPECT_EQ(check.method.stats.counts.at("painter.unresolved"), 0);
    reordered += check.method.stats.counts.at("painter.reordered");
    const api::Verification v = api::Verify(scene, o);
    EXPECT_EQ(v.report.unexplained, 0)
        << "edge " << v.report.edge << ", depth_tie " << v.report.depth_tie;
  }
  EXPECT_GT(reordered, 0);
}

TEST(Painter, StickScenePassesVerify) {
  Stats stats;
  const scene::Scene scene = scene::LoadScene(
      std::filesystem::path(TESSERA_SOURCE_DIR) / "scenes" / "sticks.json", {}, stats);
  const api::Verification v = api::Verify(scene, Painter());
  EXPECT_EQ(v.report.unexplained, 0);
  EXPECT_EQ(v.raster.stats.counts.at("painter.unresolved"), 0);
}

}  // namespace
}  // namespace tessera
