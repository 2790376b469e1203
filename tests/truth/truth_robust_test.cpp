// Truth on closed meshes and hard cases: no leaks through shared edges in
// robust mode, instance ids, bit-identical output for any thread count,
// precision far from the origin, Embree errors and bad input as Error.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "truth/detail/embree_handles.h"
#include "truth/scene_builders.h"
#include "truth/truth.h"

namespace tessera {
namespace {

using test::AddInstance;
using test::MakeMesh;
using test::MakeScene;
using test::ScreenToWorld;

VisibilityBuffer TraceScene(const scene::Scene& scene, const RenderOptions& options,
                            const SamplePattern& pattern, Stats* stats_out = nullptr) {
  Stats stats;
  truth::Tracer tracer(scene, options, stats);
  VisibilityBuffer out;
  tracer.Trace(pattern, false, out, stats);
  if (stats_out != nullptr) *stats_out = stats;
  return out;
}

SamplePattern FourSamples() {
  return SamplePattern{{{0.375, 0.125}, {0.875, 0.375}, {0.125, 0.625}, {0.625, 0.875}}};
}

glm::dvec3 Vertex(const scene::Mesh& m, std::uint32_t v) {
  return glm::dvec3(m.x[v], m.y[v], m.z[v]);
}

// w = n f / (d (f - n) + n) inverts the reversed window depth.
double ReversedToW(const scene::Camera& c, double d) {
  return c.near * c.far / (d * (c.far - c.near) + c.near);
}

TEST(Truth, RobustSphereHasNoLeaksThroughSharedEdges) {
  scene::Scene scene = MakeScene(160, 120, {0.3, 0.4, 3.2}, {0.0, 0.0, 0.0});
  const int rings = 96, segments = 192;
  AddInstance(scene, test::UvSphere(rings, segments, 1.0));
  const VisibilityBuffer out = TraceScene(scene, RenderOptions{}, FourSamples());
  const scene::Mesh& m = scene.meshes[0];
  // Every point of the polyhedron is at least cos(π/rings)·cos(π/segments)
  // from the centre, so rays passing closer than that must hit.
  const double inner = std::cos(M_PI / rings) * std::cos(M_PI / segments) - 1e-4;
  int hits = 0;
  for (int y = 0; y < scene.height; ++y) {
    for (int x = 0; x < scene.width; ++x) {
      for (int s = 0; s < 4; ++s) {
        const std::size_t i = out.Index(x, y, s);
        const glm::dvec3 e = scene.camera.eye;
        const glm::dvec3 dir =
            glm::normalize(ScreenToWorld(scene, out.SamplePosition(x, y, s), 1.0) - e);
        const double miss_distance = glm::length(glm::cross(-e, dir));
        if (miss_distance < inner) {
          ASSERT_NE(out.mesh_id[i], kNoHit) << x << "," << y;
        }
        if (miss_distance > 1.0 + 1e-6) {
          ASSERT_EQ(out.mesh_id[i], kNoHit) << x << "," << y;
        }
        if (out.mesh_id[i] == kNoHit) continue;
        ++hits;
        // The first surface must be the outside: a back face seen first
        // would mean the ray slipped through the front between triangles.
        const std::uint32_t* t = &m.indices[3 * static_cast<std::size_t>(out.prim_id[i])];
        const glm::dvec3 a = Vertex(m, t[0]);
        const glm::dvec3 n = glm::cross(Vertex(m, t[1]) - a, Vertex(m, t[2]) - a);
        ASSERT_GT(glm::dot(n, e - a), 0.0) << "back face first at " << x << "," << y;
      }
    }
  }
  EXPECT_GT(hits, 10000);
}

TEST(Truth, GridThroughSamplePositionsHasNoCracks) {
  // Vertices exactly on the sample rays: every ray meets shared vertices or
  // edges, the worst case for a non-watertight triangle test.
  scene::Scene scene = MakeScene(64, 64, {0.0, 0.0, 0.0}, {0.0, 0.0, -1.0});
  std::vector<glm::dvec3> v;
  std::vector<std::uint32_t> idx;
  const int n = 66;  // vertices at -0.5 .. 64.5: every sample centre is interior
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) v.push_back(ScreenToWorld(scene, {i - 0.5, j - 0.5}, 3.0));
  }
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      const std::uint32_t a = j * n + i;
      idx.insert(idx.end(), {a, a + n, a + n + 1, a, a + n + 1, a + 1});
    }
  }
  AddInstance(scene, MakeMesh(v, idx));
  const VisibilityBuffer out = TraceScene(scene, RenderOptions{}, SamplePattern::Center());
  for (std::size_t i = 0; i < out.num_samples(); ++i) ASSERT_NE(out.mesh_id[i], kNoHit) << i;
}

TEST(Truth, MeshIdIsTheInstanceIndex) {
  scene::Scene scene = MakeScene(64, 32, {0.0, 0.0, 3.0}, {0.0, 0.0, 0.0});
  scene.meshes.push_back(test::UvSphere(8, 16, 0.5));
  for (double x : {-1.0, 1.0}) {
    scene::Instance instance;
    instance.mesh = 0;
    instance.model[3] = glm::dvec4(x, 0.0, 0.0, 1.0);
    scene.instances.push_back(instance);
  }
  const VisibilityBuffer out = TraceScene(scene, RenderOptions{}, SamplePattern::Center());
  const std::size_t left = out.Index(32 - 13, 16, 0), right = out.Index(32 + 13, 16, 0);
  EXPECT_EQ(out.mesh_id[left], 0u);
  EXPECT_EQ(out.mesh_id[right], 1u);
  EXPECT_EQ(out.mesh_id[out.Index(32, 16, 0)], kNoHit);
}

bool SameBits(const VisibilityBuffer& a, const VisibilityBuffer& b) {
  const auto same = [](const auto& x, const auto& y) {
    return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0;
  };
  return same(a.depth, b.depth) && same(a.mesh_id, b.mesh_id) && same(a.prim_id, b.prim_id) &&
         same(a.b1, b.b1) && same(a.b2, b.b2);
}

TEST(Truth, IdenticalForRepeatsAndThreadCounts) {
  scene::Scene scene = MakeScene(150, 100, {0.0, 0.6, 3.0}, {0.0, 0.0, 0.0});
  AddInstance(scene, test::UvSphere(40, 80, 0.8));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  std::vector<glm::dvec3> soup;
  std::vector<std::uint32_t> idx;
  for (std::uint32_t t = 0; t < 300; ++t) {
    const glm::dvec3 c(u(rng), u(rng), u(rng));
    for (int k = 0; k < 3; ++k) soup.push_back(c + 0.15 * glm::dvec3(u(rng), u(rng), u(rng)));
    idx.insert(idx.end(), {3 * t, 3 * t + 1, 3 * t + 2});
  }
  AddInstance(scene, MakeMesh(soup, idx));
  RenderOptions one;
  one.threads = 1;
  RenderOptions two;
  two.threads = 2;
  const VisibilityBuffer a = TraceScene(scene, one, FourSamples());
  const VisibilityBuffer b = TraceScene(scene, one, FourSamples());
  const VisibilityBuffer c = TraceScene(scene, two, FourSamples());
  EXPECT_TRUE(SameBits(a, b));
  EXPECT_TRUE(SameBits(a, c));
}

TEST(Truth, FarFromTheOriginKeepsFloatPrecisionNearTheCamera) {
  const glm::dvec3 offset(1e6, 0.0, 1e6);
  scene::Scene scene = MakeScene(96, 64, offset + glm::dvec3(0.2, 0.3, 3.0), offset);
  // A quad at view depth 2.345 in local coordinates, placed by the model
  // matrix: world coordinates near 1e6 have a float spacing of 0.0625, so
  // only camera-relative vertices can give depth to a few ulps.
  std::vector<glm::dvec3> quad;
  for (glm::dvec2 s :
       {glm::dvec2(10, 54), glm::dvec2(86, 54), glm::dvec2(86, 10), glm::dvec2(10, 10)}) {
    quad.push_back(ScreenToWorld(scene, s, 2.345) - offset);
  }
  glm::dmat4 model(1.0);
  model[3] = glm::dvec4(offset, 1.0);
  AddInstance(scene, MakeMesh(quad, {0, 1, 2, 0, 2, 3}), model);
  const VisibilityBuffer out = TraceScene(scene, RenderOptions{}, SamplePattern::Center());
  const double d =
      WindowDepth(DepthFormat::kF32Reversed, scene.camera.near, scene.camera.far, 2.345);
  const std::size_t centre = out.Index(48, 32, 0);
  ASSERT_EQ(out.mesh_id[centre], 0u);
  EXPECT_NEAR(out.depth[centre], d, 8.0 * DepthResolution(DepthFormat::kF32Reversed, d));

  // The far_offset workload's shape: a sphere at 1e6 seen from beside it.
  scene::Scene sphere = MakeScene(96, 64, offset + glm::dvec3(0.0, 0.5, 3.0), offset);
  AddInstance(sphere, test::UvSphere(64, 128, 1.0), model);
  const VisibilityBuffer s = TraceScene(sphere, RenderOptions{}, SamplePattern::Center());
  int checked = 0;
  for (int y = 0; y < sphere.height; ++y) {
    for (int x = 0; x < sphere.width; ++x) {
      const glm::dvec3 e = sphere.camera.eye - offset;
      const glm::dvec3 p = ScreenToWorld(sphere, s.SamplePosition(x, y, 0), 1.0) - offset;
      const glm::dvec3 dir = p - e;  // view depth 1 per unit of parameter
      // Analytic ray-sphere entry |e + t dir| = 1, t = view depth.
      const double qa = glm::dot(dir, dir), qb = glm::dot(e, dir), qc = glm::dot(e, e) - 1.0;
      const double disc = qb * qb - qa * qc;
      if (disc < 0.1 * qa) continue;  // away from the silhouette
      const double w_sphere = (-qb - std::sqrt(disc)) / qa;
      const std::size_t i = s.Index(x, y, 0);
      ASSERT_NE(s.mesh_id[i], kNoHit);
      EXPECT_NEAR(ReversedToW(sphere.camera, s.depth[i]), w_sphere, 0.01);
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
}

TEST(Truth, EmbreeErrorsBecomeErrors) {
  truth::detail::Device device("");
  truth::detail::SceneHandle scene = device.NewScene();
  truth::detail::GeometryHandle geometry = device.NewGeometry(RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcAttachGeometryByID(scene.get(), geometry.get(), 0);
  device.Check("first attach");
  rtcAttachGeometryByID(scene.get(), geometry.get(), 0);  // the id is taken
  try {
    device.Check("second attach");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("embree: RTC_ERROR_INVALID_OPERATION: "),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("second attach"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(device.Check("after the error was reported"));
}

void ExpectError(const scene::Scene& scene, const std::string& needle) {
  Stats stats;
  try {
    truth::Tracer tracer(scene, RenderOptions{}, stats);
    FAIL() << "no error, expected " << needle;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Truth, RejectsBadScenesWithNamedProblems) {
  scene::Scene base = MakeScene(16, 16, {0.0, 0.0, 3.0}, {0.0, 0.0, 0.0});
  base.source = "bad.json";
  const scene::Mesh tri = MakeMesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {0, 1, 2});
  scene::Scene s = base;
  AddInstance(s, tri);
  s.instances[0].mesh = 4;
  ExpectError(s, "bad.json: instance 0 uses mesh 4 but the scene has 1 meshes");
  s = base;
  AddInstance(s, MakeMesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {0, 1, 2, 0, 2, 3}));
  ExpectError(s, "face 1 uses vertex 3 but the mesh has 3 vertices");
  s = base;
  AddInstance(s, MakeMesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {0, 1}));
  ExpectError(s, "not a multiple of 3");
  s = base;
  glm::dmat4 projective(1.0);
  projective[2][3] = -1.0;
  AddInstance(s, tri, projective);
  ExpectError(s, "not affine");
}

TEST(Truth, RecordsTimingsAndRayCount) {
  scene::Scene scene = MakeScene(40, 30, {0.0, 0.0, 3.0}, {0.0, 0.0, 0.0});
  AddInstance(scene, test::UvSphere(8, 16, 1.0));
  Stats stats;
  TraceScene(scene, RenderOptions{}, FourSamples(), &stats);
  EXPECT_EQ(stats.counts.at("truth.rays"), 40 * 30 * 4);
  EXPECT_GE(stats.timings_ms.at("truth.build"), 0.0);
  EXPECT_GE(stats.timings_ms.at("truth.trace"), 0.0);
}

TEST(Truth, RejectsAnEmptyPattern) {
  scene::Scene scene = MakeScene(8, 8, {0.0, 0.0, 3.0}, {0.0, 0.0, 0.0});
  Stats stats;
  truth::Tracer tracer(scene, RenderOptions{}, stats);
  VisibilityBuffer out;
  EXPECT_THROW(tracer.Trace(SamplePattern{}, false, out, stats), Error);
}

}  // namespace
}  // namespace tessera
