// Truth precision where single-precision Embree alone is not enough: needle
// triangles (whose float edge tests can accept rays pixels away) and
// triangles huge compared with their distance from the eye (guard_band,
// near_crossing), whose float vertices alone misplace edges by pixels.
#include <gtest/gtest.h>

#include <cmath>

#include "truth/scene_builders.h"
#include "truth/truth.h"

namespace tessera {
namespace {

using test::AddInstance;
using test::MakeMesh;
using test::MakeScene;

VisibilityBuffer TraceScene(const scene::Scene& scene) {
  Stats stats;
  truth::Tracer tracer(scene, RenderOptions{}, stats);
  VisibilityBuffer out;
  tracer.Trace(SamplePattern::Center(), false, out, stats);
  return out;
}

// Screen position of a world point (w > 0), from the independent camera basis.
glm::dvec2 Project(const scene::Scene& scene, const glm::dvec3& p) {
  const test::CameraBasis b = test::Basis(scene);
  const glm::dvec3 r = p - b.eye;
  const double w = glm::dot(r, b.forward);
  const double ndc_x = glm::dot(r, b.right) / (w * b.tan_x);
  const double ndc_y = glm::dot(r, b.up) / (w * b.tan_y);
  return {(ndc_x + 1.0) * 0.5 * scene.width, (1.0 - ndc_y) * 0.5 * scene.height};
}

double DistanceToSegment(glm::dvec2 p, glm::dvec2 a, glm::dvec2 b) {
  const glm::dvec2 ab = b - a;
  const double t = std::clamp(glm::dot(p - a, ab) / glm::dot(ab, ab), 0.0, 1.0);
  return glm::length(p - (a + t * ab));
}

TEST(Truth, NeedleTrianglesAreNotHitAwayFromThemselves) {
  // A triangle of the slivers workload: 33 px long, below 1e-3 px² in area.
  // Embree's robust float test accepted a ray 2.6 px beyond its end.
  scene::Scene scene = MakeScene(1920, 1080, {0.0, 7.8, 39.0}, {0.0, 0.0, 0.0});
  const glm::dvec3 v0(0.501143813, 0.787637889, 0.472720653);
  const glm::dvec3 v1(-0.188173458, 0.0631783232, 0.472720653);
  const glm::dvec3 v2(0.1564859, 0.425407439, 0.472720653);
  AddInstance(scene, MakeMesh({v0, v1, v2}, {0, 1, 2}));
  const VisibilityBuffer out = TraceScene(scene);
  const glm::dvec2 a = Project(scene, v0), b = Project(scene, v1), c = Project(scene, v2);
  for (int y = 500; y < 560; ++y) {
    for (int x = 940; x < 1000; ++x) {
      if (out.mesh_id[out.Index(x, y, 0)] == kNoHit) continue;
      const glm::dvec2 p(x + 0.5, y + 0.5);
      const double d = std::fmin(DistanceToSegment(p, a, b),
                                 std::fmin(DistanceToSegment(p, b, c), DistanceToSegment(p, c, a)));
      EXPECT_LT(d, 1e-3) << "hit at " << x << "," << y << ", " << d << " px from the needle";
    }
  }
}

TEST(Truth, HugeTrianglesKeepTheirSharedEdgeInPlace) {
  // A quad 1e5 units wide under the camera, split along a diagonal that
  // crosses the view: which triangle a sample sees must follow the exact
  // diagonal except within 1e-3 px of it.
  scene::Scene scene = MakeScene(320, 180, {0.0, 0.6, 3.0}, {0.0, 0.0, 0.0});
  const double s = 1e5;
  const glm::dvec3 p0(-s, -0.5, s), p1(s, -0.5, s), p2(s, -0.5, -s), p3(-s, -0.5, -s);
  // The diagonal p1-p3 is the line x = z, which crosses the view.
  AddInstance(scene, MakeMesh({p0, p1, p2, p3}, {0, 1, 3, 1, 2, 3}));
  const VisibilityBuffer out = TraceScene(scene);
  const test::CameraBasis basis = test::Basis(scene);
  int checked = 0;
  for (int y = 0; y < scene.height; ++y) {
    for (int x = 0; x < scene.width; ++x) {
      const std::size_t i = out.Index(x, y, 0);
      // Where the sample's ray meets the plane y = -0.5, and on which side
      // of x = z that point lies; samples near the diagonal's screen line are skipped.
      const glm::dvec3 dir = test::ScreenToWorld(scene, {x + 0.5, y + 0.5}, 1.0) - basis.eye;
      if (dir.y >= 0.0) continue;
      const double t = (-0.5 - basis.eye.y) / dir.y;
      if (glm::dot(t * dir, basis.forward) > 100.0) continue;  // beyond far
      const glm::dvec3 hit = basis.eye + t * dir;
      const glm::dvec2 q0 = Project(scene, {-1.0, -0.5, -1.0}),
                       q1 = Project(scene, {1.0, -0.5, 1.0});
      const glm::dvec2 e = glm::normalize(q1 - q0);
      const glm::dvec2 r = glm::dvec2(x + 0.5, y + 0.5) - q0;
      if (std::fabs(e.x * r.y - e.y * r.x) < 1e-3) continue;
      ASSERT_NE(out.mesh_id[i], kNoHit) << x << "," << y;
      const std::uint32_t expected = hit.x - hit.z > 0.0 ? 1u : 0u;
      EXPECT_EQ(out.prim_id[i], expected) << "at " << x << "," << y;
      ++checked;
    }
  }
  EXPECT_GT(checked, 10000);
}

TEST(Truth, SplitTrianglesStayWatertightAndMapBackToTheirTriangle) {
  // A floor of 5-unit quads from under the eye to beyond far: the near ones
  // span many depth slabs and cross the sides of the view, so they are cut
  // into pieces. No sample may fall through, and every hit must report its
  // own triangle and barycentrics, reproducing a point on the sample's ray.
  scene::Scene scene = MakeScene(320, 180, {0.3, 0.6, 3.0}, {0.0, 0.0, 0.0});
  std::vector<glm::dvec3> v;
  std::vector<std::uint32_t> idx;
  const int n = 8;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) v.push_back({-20.0 + 5.0 * i, -0.5, -20.0 + 5.0 * j});
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const std::uint32_t a = j * (n + 1) + i;
      idx.insert(idx.end(), {a, a + n + 1, a + n + 2, a, a + n + 2, a + 1});
    }
  }
  AddInstance(scene, MakeMesh(v, idx));
  const VisibilityBuffer out = TraceScene(scene);
  const scene::Mesh& m = scene.meshes[0];
  const test::CameraBasis basis = test::Basis(scene);
  int hits = 0;
  for (int y = 0; y < scene.height; ++y) {
    for (int x = 0; x < scene.width; ++x) {
      const glm::dvec3 dir = test::ScreenToWorld(scene, {x + 0.5, y + 0.5}, 1.0) - basis.eye;
      const double t = dir.y < 0.0 ? (-0.5 - basis.eye.y) / dir.y : -1.0;  // t = view depth
      const glm::dvec3 floor = basis.eye + t * dir;
      const bool inside = t > 0.0 && t < 100.0 && floor.z > -19.9;
      const std::size_t i = out.Index(x, y, 0);
      if (!inside) continue;
      ASSERT_NE(out.mesh_id[i], kNoHit) << "crack at " << x << "," << y;
      const std::uint32_t* tri = &m.indices[3 * static_cast<std::size_t>(out.prim_id[i])];
      const auto at = [&](int k) { return glm::dvec3(m.x[tri[k]], m.y[tri[k]], m.z[tri[k]]); };
      const double b1 = out.b1[i], b2 = out.b2[i];
      const glm::dvec3 p = (1.0 - b1 - b2) * at(0) + b1 * at(1) + b2 * at(2);
      EXPECT_LT(glm::length(p - floor), 1e-4 * t) << x << "," << y;
      ++hits;
    }
  }
  EXPECT_GT(hits, 20000);
}

TEST(Truth, EmptySceneTracesToMisses) {
  const scene::Scene scene = MakeScene(13, 7, {0.0, 0.0, 3.0}, {0.0, 0.0, 0.0});
  const VisibilityBuffer out = TraceScene(scene);
  ASSERT_EQ(out.num_samples(), 13u * 7u);
  for (std::size_t i = 0; i < out.num_samples(); ++i) {
    EXPECT_EQ(out.mesh_id[i], kNoHit);
    EXPECT_EQ(out.depth[i], ClearDepth(DepthFormat::kF32Reversed));
  }
}

}  // namespace
}  // namespace tessera
