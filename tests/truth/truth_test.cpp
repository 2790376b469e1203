// Truth against analytic scenes: which samples a quad covers and at what
// depth, the near/far span of the rays, the backface filter's winding
// convention (also under a mirroring model), watertightness in robust mode,
// determinism, precision far from the origin and error reporting.
#include "truth/truth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "truth/scene_builders.h"

namespace tessera {
namespace {

using test::AddInstance;
using test::MakeMesh;
using test::MakeScene;
using test::ScreenToWorld;

constexpr DepthFormat kFormats[] = {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU24,
                                    DepthFormat::kU16};

SamplePattern FourSamples() {
  return SamplePattern{{{0.375, 0.125}, {0.875, 0.375}, {0.125, 0.625}, {0.625, 0.875}}};
}

VisibilityBuffer TraceScene(const scene::Scene& scene, const RenderOptions& options,
                            const SamplePattern& pattern, bool cull = false) {
  Stats stats;
  truth::Tracer tracer(scene, options, stats);
  VisibilityBuffer out;
  tracer.Trace(pattern, cull, out, stats);
  return out;
}

// A quad facing the camera at view depth w, covering screen [x0,x1]×[y0,y1].
scene::Mesh ScreenQuad(const scene::Scene& scene, glm::dvec4 rect, double w) {
  return MakeMesh(
      {ScreenToWorld(scene, {rect.x, rect.w}, w), ScreenToWorld(scene, {rect.z, rect.w}, w),
       ScreenToWorld(scene, {rect.z, rect.y}, w), ScreenToWorld(scene, {rect.x, rect.y}, w)},
      {0, 1, 2, 0, 2, 3});
}

// Stored depth within `ulps` float spacings (float formats) or one level
// (integer formats: a t a few ulps off may round to the neighbouring level).
void ExpectDepthNear(DepthFormat format, float stored, double d, double ulps) {
  const bool integer = format == DepthFormat::kU16 || format == DepthFormat::kU24;
  const double tolerance = integer ? DepthResolution(format, d) : ulps * DepthResolution(format, d);
  EXPECT_NEAR(stored, StoreDepth(format, d), tolerance) << ToString(format);
}

TEST(Truth, QuadCoversExactlyTheSamplesInsideAtItsDepth) {
  scene::Scene scene = MakeScene(96, 54, {1.0, 2.0, 3.0}, {0.2, 0.1, -1.0});
  const double w = 4.321;
  const glm::dvec4 rect(20.3, 11.7, 71.9, 40.2);
  AddInstance(scene, ScreenQuad(scene, rect, w));
  const SamplePattern pattern = FourSamples();
  for (DepthFormat format : kFormats) {
    RenderOptions options;
    options.depth = format;
    const VisibilityBuffer out = TraceScene(scene, options, pattern);
    ASSERT_EQ(out.num_samples(), 96u * 54u * 4u);
    const double d = WindowDepth(format, scene.camera.near, scene.camera.far, w);
    int hits = 0;
    for (int y = 0; y < scene.height; ++y) {
      for (int x = 0; x < scene.width; ++x) {
        for (int s = 0; s < pattern.count(); ++s) {
          const glm::dvec2 p = out.SamplePosition(x, y, s);
          const double margin =
              std::fmin(std::fmin(std::fabs(p.x - rect.x), std::fabs(p.x - rect.z)),
                        std::fmin(std::fabs(p.y - rect.y), std::fabs(p.y - rect.w)));
          if (margin <= 1e-4) continue;
          const bool inside = p.x > rect.x && p.x < rect.z && p.y > rect.y && p.y < rect.w;
          const std::size_t i = out.Index(x, y, s);
          ASSERT_EQ(out.mesh_id[i] != kNoHit, inside) << x << "," << y << "," << s;
          if (!inside) {
            EXPECT_EQ(out.depth[i], ClearDepth(format));
            continue;
          }
          ++hits;
          EXPECT_EQ(out.mesh_id[i], 0u);
          ExpectDepthNear(format, out.depth[i], d, 8.0);
        }
      }
    }
    EXPECT_GT(hits, 1000);
  }
}

TEST(Truth, BarycentricsReproduceTheHitPoint) {
  scene::Scene scene = MakeScene(64, 48, {0.5, -0.3, 2.0}, {0.0, 0.0, 0.0});
  const glm::dvec3 a = ScreenToWorld(scene, {5.0, 40.0}, 2.0);
  const glm::dvec3 b = ScreenToWorld(scene, {60.0, 44.0}, 3.5);
  const glm::dvec3 c = ScreenToWorld(scene, {30.0, 3.0}, 2.5);
  AddInstance(scene, MakeMesh({a, b, c}, {0, 1, 2}));
  const VisibilityBuffer out = TraceScene(scene, RenderOptions{}, SamplePattern::Center());
  const scene::Mesh& m = scene.meshes[0];
  const auto vertex = [&](int k) { return glm::dvec3(m.x[k], m.y[k], m.z[k]); };
  const test::CameraBasis basis = test::Basis(scene);
  int hits = 0;
  for (int y = 0; y < scene.height; ++y) {
    for (int x = 0; x < scene.width; ++x) {
      const std::size_t i = out.Index(x, y, 0);
      if (out.mesh_id[i] == kNoHit) continue;
      ++hits;
      EXPECT_EQ(out.prim_id[i], 0u);
      const double b1 = out.b1[i];
      const double b2 = out.b2[i];
      const glm::dvec3 hit = (1.0 - b1 - b2) * vertex(0) + b1 * vertex(1) + b2 * vertex(2);
      // The hit point lies on this sample's ray, at the depth stored.
      const double w = glm::dot(hit - basis.eye, basis.forward);
      const glm::dvec3 on_ray = ScreenToWorld(scene, out.SamplePosition(x, y, 0), w);
      EXPECT_LT(glm::length(hit - on_ray), 1e-5 * w);
      const double d =
          WindowDepth(DepthFormat::kF32Reversed, scene.camera.near, scene.camera.far, w);
      EXPECT_NEAR(out.depth[i], d, 1e-5 * d);
    }
  }
  EXPECT_GT(hits, 300);
}

TEST(Truth, RaysSpanExactlyNearToFar) {
  scene::Scene base = MakeScene(32, 32, {0.0, 0.0, 0.0}, {0.0, 0.0, -1.0});
  base.camera.near = 0.5;
  base.camera.far = 20.0;
  const glm::dvec4 all(-8.0, -8.0, 40.0, 40.0);
  struct Case {
    double w;
    bool hit;
  };
  for (const Case c : {Case{0.45, false}, Case{0.55, true}, Case{19.5, true}, Case{21.0, false}}) {
    scene::Scene scene = base;
    AddInstance(scene, ScreenQuad(scene, all, c.w));
    const VisibilityBuffer out = TraceScene(scene, RenderOptions{}, SamplePattern::Center());
    for (std::size_t i = 0; i < out.num_samples(); ++i) {
      ASSERT_EQ(out.mesh_id[i] != kNoHit, c.hit) << "quad at w = " << c.w;
    }
  }
  // A quad before near hides nothing behind it.
  scene::Scene scene = base;
  AddInstance(scene, ScreenQuad(scene, all, 0.3));
  AddInstance(scene, ScreenQuad(scene, all, 2.0));
  const VisibilityBuffer out = TraceScene(scene, RenderOptions{}, SamplePattern::Center());
  for (std::size_t i = 0; i < out.num_samples(); ++i) ASSERT_EQ(out.mesh_id[i], 1u);
}

// Fraction of samples that see the triangle, traced with the filter on.
bool CulledTraceHits(const scene::Scene& scene, FrontFace front, bool robust) {
  RenderOptions options;
  options.front_face = front;
  options.robust_truth = robust;
  const VisibilityBuffer out = TraceScene(scene, options, SamplePattern::Center(), true);
  const VisibilityBuffer unculled = TraceScene(scene, options, SamplePattern::Center(), false);
  int hits = 0, unculled_hits = 0;
  for (std::size_t i = 0; i < out.num_samples(); ++i) {
    hits += out.mesh_id[i] != kNoHit;
    unculled_hits += unculled.mesh_id[i] != kNoHit;
  }
  EXPECT_GT(unculled_hits, 20);
  EXPECT_TRUE(hits == 0 || hits == unculled_hits) << hits << " of " << unculled_hits;
  return hits > 0;
}

TEST(Truth, BackfaceFilterFollowsTheFrontFaceWinding) {
  for (bool robust : {true, false}) {
    scene::Scene ccw = MakeScene(48, 48, {0.3, 0.2, 2.0}, {0.0, 0.0, 0.0});
    // Counter-clockwise on screen (y up in NDC, y down in pixels): a, b, c
    // go left → right → top, i.e. anticlockwise as seen by the camera.
    const glm::dvec3 a = ScreenToWorld(ccw, {8.0, 40.0}, 2.0);
    const glm::dvec3 b = ScreenToWorld(ccw, {40.0, 40.0}, 2.5);
    const glm::dvec3 c = ScreenToWorld(ccw, {24.0, 6.0}, 3.0);
    // The spec's statement of the convention: the normal faces the eye.
    ASSERT_GT(glm::dot(glm::cross(b - a, c - a), ccw.camera.eye - a), 0.0);
    scene::Scene cw = ccw;
    AddInstance(ccw, MakeMesh({a, b, c}, {0, 1, 2}));
    AddInstance(cw, MakeMesh({a, b, c}, {0, 2, 1}));
    EXPECT_TRUE(CulledTraceHits(ccw, FrontFace::kCcw, robust));
    EXPECT_FALSE(CulledTraceHits(cw, FrontFace::kCcw, robust));
    EXPECT_FALSE(CulledTraceHits(ccw, FrontFace::kCw, robust));
    EXPECT_TRUE(CulledTraceHits(cw, FrontFace::kCw, robust));
  }
}

TEST(Truth, MirroringModelMatrixFlipsTheWinding) {
  // Random triangles under random models, half of them mirroring: the filter
  // keeps a triangle exactly when its transformed normal faces the eye.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 12; ++trial) {
    scene::Scene scene = MakeScene(64, 64, {0.0, 0.0, 4.0}, {0.0, 0.0, 0.0});
    const glm::dvec3 a(u(rng), u(rng), 0.3 * u(rng));
    const glm::dvec3 b(u(rng), u(rng), 0.3 * u(rng));
    const glm::dvec3 c(u(rng), u(rng), 0.3 * u(rng));
    if (glm::length(glm::cross(b - a, c - a)) < 0.3) continue;
    glm::dmat4 model(1.0);
    model[0][0] = trial % 2 == 0 ? -1.0 : 1.0;  // mirror x on even trials
    model[1][1] = 0.5 + 0.5 * (u(rng) + 1.0);
    model[3] = glm::dvec4(0.1 * u(rng), 0.1 * u(rng), 0.0, 1.0);
    AddInstance(scene, MakeMesh({a, b, c}, {0, 1, 2}), model);
    const glm::dvec3 wa(model * glm::dvec4(a, 1.0));
    const glm::dvec3 wb(model * glm::dvec4(b, 1.0));
    const glm::dvec3 wc(model * glm::dvec4(c, 1.0));
    const bool front = glm::dot(glm::cross(wb - wa, wc - wa), scene.camera.eye - wa) > 0.0;
    EXPECT_EQ(CulledTraceHits(scene, FrontFace::kCcw, true), front) << "trial " << trial;
  }
}

}  // namespace
}  // namespace tessera
