// The reference rasterizer against a brute-force ray caster written here in
// double: a big triangle crossing the near plane with a vertex behind the
// eye, a triangle spanning 1e7 pixels (guard band), and random scenes, for
// every sub-pixel precision. Disagreements are allowed only within the edge
// band of a boundary line or at depth ties.
#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "compare/detail/classify.h"
#include "compare/detail/screen_triangle.h"
#include "raster/detail/fixed.h"
#include "raster/raster.h"
#include "raster/test_oracle.h"

namespace tessera::raster {
namespace {

using testing::CameraRays;
using testing::OracleTriangle;

scene::Camera LookDownZ() {
  scene::Camera c;
  c.eye = glm::dvec3(0.0);
  c.target = glm::dvec3(0, 0, -1);
  c.up = glm::dvec3(0, 1, 0);
  c.fov_y_deg = 60.0;
  c.near = 0.5;
  c.far = 50.0;
  return c;
}

struct OracleResult {
  std::optional<testing::Hit> hit;
  std::uint32_t mesh_id = kNoHit, prim_id = kNoHit;
};

// The nearest hit along the sample's ray; equal depths keep the earlier one.
OracleResult CastRay(const std::vector<OracleTriangle>& tris, const CameraRays& cam,
                     glm::dvec2 sample) {
  OracleResult best;
  const glm::dvec3 dir = cam.ViewDir(sample);
  for (const OracleTriangle& t : tris) {
    const auto hit = testing::Intersect(t.v, dir, cam.near, cam.far);
    if (hit && (!best.hit || hit->w < best.hit->w)) {
      best.hit = hit;
      best.mesh_id = t.mesh_id;
      best.prim_id = t.prim_id;
    }
  }
  return best;
}

const OracleTriangle* Find(const std::vector<OracleTriangle>& tris, std::uint32_t mesh,
                           std::uint32_t prim) {
  for (const OracleTriangle& t : tris) {
    if (t.mesh_id == mesh && t.prim_id == prim) return &t;
  }
  return nullptr;
}

// The one definition of a sample's barycentrics that shading uses
// (scene::RayBarycentrics), from the scene's own view matrix and view ray.
glm::dvec3 DefinedBarycentrics(const scene::Scene& s, std::uint32_t mesh, std::uint32_t prim,
                               glm::dvec2 p) {
  const glm::dmat4 model_view = scene::ViewMatrix(s.camera) * s.instances[mesh].model;
  const scene::Mesh& m = s.meshes[s.instances[mesh].mesh];
  std::array<glm::dvec3, 3> q;
  for (int k = 0; k < 3; ++k) {
    const std::uint32_t v = m.indices[3 * std::size_t{prim} + k];
    q[k] = glm::dvec3(model_view * glm::dvec4(m.x[v], m.y[v], m.z[v], 1.0));
  }
  return scene::RayBarycentrics(q).At(scene::ViewRays(s.camera, s.width, s.height).At(p));
}

struct Agreement {
  int agree = 0, edge = 0, tie = 0, unexplained = 0;
  int covered = 0;  ///< agreeing samples where a surface is seen
};

// Compares every sample of `vis` with the ray caster. Where both see the same
// triangle, depth must match the hit, and so must the barycentrics that
// shading derives for the sample (the rasterizer stores none); the fast
// contract's depth may also move by its bound, taken from compare's exact
// geometry.
Agreement Compare(const scene::Scene& s, const RenderOptions& options,
                  const VisibilityBuffer& vis) {
  compare::detail::TriangleCache geometry(s, options.depth);
  const CameraRays cam(s);
  const auto tris = testing::ViewTriangles(s, cam);
  const double band = testing::EdgeBand(options.subpixel_bits);
  Agreement a;
  for (int y = 0; y < vis.height; ++y) {
    for (int x = 0; x < vis.width; ++x) {
      for (int k = 0; k < vis.pattern.count(); ++k) {
        const glm::dvec2 p = vis.SamplePosition(x, y, k);
        const std::size_t i = vis.Index(x, y, k);
        const OracleResult want = CastRay(tris, cam, p);
        const OracleTriangle* got = Find(tris, vis.mesh_id[i], vis.prim_id[i]);
        const bool got_hit = vis.mesh_id[i] != kNoHit;
        if (want.mesh_id == vis.mesh_id[i] && want.prim_id == vis.prim_id[i]) {
          ++a.agree;
          if (!got_hit) continue;
          ++a.covered;
          const double d = WindowDepth(options.depth, cam.near, cam.far, want.hit->w);
          const double fast_bound =
              options.precision == Precision::kFast
                  ? compare::detail::FastDepthBound(geometry.Get(vis.mesh_id[i], vis.prim_id[i]),
                                                    d, options.subpixel_bits)
                  : 0.0;
          EXPECT_NEAR(vis.depth[i], d,
                      2.0 * DepthResolution(options.depth, d) + 1e-12 + fast_bound)
              << "sample " << x << "," << y << "," << k;
          // Both are the barycentrics of the same ray's hit on the same plane
          // in double (Cramer's rule here, signed volumes there): they differ
          // by rounding only, far below 1e-9 on these well-conditioned hits.
          EXPECT_FALSE(vis.has_barycentrics());
          const glm::dvec3 b = DefinedBarycentrics(s, vis.mesh_id[i], vis.prim_id[i], p);
          EXPECT_NEAR(b.y, want.hit->b1, 1e-9) << x << "," << y << "," << k;
          EXPECT_NEAR(b.z, want.hit->b2, 1e-9) << x << "," << y << "," << k;
          continue;
        }
        const OracleTriangle* expected = Find(tris, want.mesh_id, want.prim_id);
        double dist = std::numeric_limits<double>::infinity();
        if (got) dist = std::min(dist, testing::BoundaryDistance(cam, got->v, p));
        if (expected) dist = std::min(dist, testing::BoundaryDistance(cam, expected->v, p));
        if (dist <= band) {
          ++a.edge;
          continue;
        }
        const auto other = got ? testing::Intersect(got->v, cam.ViewDir(p), cam.near, cam.far)
                               : std::nullopt;
        if (other && want.hit) {
          const double d1 = WindowDepth(options.depth, cam.near, cam.far, want.hit->w);
          const double d2 = WindowDepth(options.depth, cam.near, cam.far, other->w);
          if (std::abs(d1 - d2) <= 2.0 * DepthResolution(options.depth, d1)) {
            ++a.tie;
            continue;
          }
        }
        ++a.unexplained;
        ADD_FAILURE() << "unexplained sample " << x << "," << y << "," << k << ": raster "
                      << vis.mesh_id[i] << "/" << vis.prim_id[i] << ", rays " << want.mesh_id
                      << "/" << want.prim_id;
      }
    }
  }
  return a;
}

class RasterBits : public ::testing::TestWithParam<int> {};

TEST_P(RasterBits, NearCrossingTriangleMatchesRayCasting) {
  scene::Scene s = testing::MakeScene(80, 60, LookDownZ());
  const CameraRays cam(s);
  // Two vertices in front (one at 0.6 near the near plane) and one behind
  // the eye, so the clipped polygon is a quad whose near edge crosses the view.
  scene::Mesh m;
  testing::AddTriangle(m, cam.FromView({-3.0, -2.0, 4.0}), cam.FromView({4.0, -1.0, 0.6}),
                       cam.FromView({0.5, 3.0, -2.0}));
  testing::AddInstance(s, m, glm::dmat4(1.0));
  for (DepthFormat format : {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU16}) {
    for (Precision precision : {Precision::kExact, Precision::kFast}) {
      RenderOptions options;
      options.subpixel_bits = GetParam();
      options.depth = format;
      options.precision = precision;
      VisibilityBuffer vis;
      Stats stats;
      RasterizeReference(s, options, testing::FourSamples(), vis, stats);
      EXPECT_EQ(stats.counts["triangles.clipped"], 1);
      EXPECT_EQ(stats.counts["triangles.rasterized"], 1);
      const Agreement a = Compare(s, options, vis);
      EXPECT_EQ(a.unexplained, 0);
      EXPECT_GT(a.covered, 4000);
      EXPECT_LT(a.edge, a.agree / 20);
    }
  }
}

TEST_P(RasterBits, GuardBandTriangleMatchesRayCasting) {
  scene::Scene s = testing::MakeScene(64, 48, LookDownZ());
  const CameraRays cam(s);
  // Screen positions about 1e7 px apart, far outside every guard band.
  scene::Mesh m;
  testing::AddTriangle(m, cam.ScreenToWorld({-4e6, -3e6}, 3.0),
                       cam.ScreenToWorld({6e6, 1e6}, 5.0), cam.ScreenToWorld({30.0, 5e6}, 4.0));
  testing::AddInstance(s, m, glm::dmat4(1.0));
  RenderOptions options;
  options.subpixel_bits = GetParam();
  VisibilityBuffer vis;
  Stats stats;
  RasterizeReference(s, options, testing::FourSamples(), vis, stats);
  // Clipped against the guard band only when 6e6 px exceeds it (not at 4 bits).
  const bool beyond = 6e6 > detail::GuardBandPx(options.subpixel_bits);
  EXPECT_EQ(stats.counts["triangles.clipped"], beyond ? 1 : 0);
  const Agreement a = Compare(s, options, vis);
  EXPECT_EQ(a.unexplained, 0);
  EXPECT_EQ(a.covered, 64 * 48 * 4);  // it covers the whole view
}

TEST_P(RasterBits, LargeTriangleInsideGuardBandIsNotClipped) {
  scene::Scene s = testing::MakeScene(64, 48, LookDownZ());
  const CameraRays cam(s);
  scene::Mesh m;  // +-8000 px: inside the guard band even at 16 bits (16383 px)
  testing::AddTriangle(m, cam.ScreenToWorld({-8000, -7000}, 3.0),
                       cam.ScreenToWorld({8000, 20}, 5.0), cam.ScreenToWorld({30.0, 8000}, 4.0));
  testing::AddInstance(s, m, glm::dmat4(1.0));
  RenderOptions options;
  options.subpixel_bits = GetParam();
  VisibilityBuffer vis;
  Stats stats;
  RasterizeReference(s, options, testing::FourSamples(), vis, stats);
  EXPECT_EQ(stats.counts["triangles.clipped"], 0);
  EXPECT_EQ(Compare(s, options, vis).unexplained, 0);
}

// Random triangles (some interpenetrating) in two instances.
scene::Scene RandomScene(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), depth(2.0, 9.0), size(0.3, 1.5);
  scene::Scene s = testing::MakeScene(96, 64, LookDownZ());
  const CameraRays cam(s);
  for (int instance = 0; instance < 2; ++instance) {
    scene::Mesh m;
    for (int t = 0; t < 30; ++t) {
      const double w = depth(rng);
      const glm::dvec3 c(u(rng) * w * 0.5, u(rng) * w * 0.4, w);
      const double r = size(rng);
      glm::dvec3 v[3];
      for (glm::dvec3& p : v) p = c + r * glm::dvec3(u(rng), u(rng), u(rng));
      testing::AddTriangle(m, cam.FromView(v[0]), cam.FromView(v[1]), cam.FromView(v[2]));
    }
    const double angle = u(rng);
    glm::dmat4 model = glm::rotate(glm::dmat4(1.0), 0.1 * angle, glm::dvec3(0, 1, 0));
    testing::AddInstance(s, m, model);
  }
  return s;
}

TEST_P(RasterBits, RandomScenesMatchRayCastingUpToEdgesAndTies) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const scene::Scene s = RandomScene(seed);
    for (DepthFormat format : {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU24,
                               DepthFormat::kU16}) {
      RenderOptions options;
      options.subpixel_bits = GetParam();
      options.depth = format;
      options.cull = kCullNone;
      VisibilityBuffer vis;
      Stats stats;
      RasterizeReference(s, options, testing::FourSamples(), vis, stats);
      const Agreement a = Compare(s, options, vis);
      EXPECT_EQ(a.unexplained, 0) << "seed " << seed << " " << ToString(format);
      EXPECT_LT(a.edge + a.tie, a.agree / 20) << "seed " << seed << " " << ToString(format);
      EXPECT_GT(a.covered, 96 * 64 * 4 / 4) << "seed " << seed;
    }
  }
}

// Big random triangles around the camera: many cross the near plane (some
// with vertices behind the eye), the far plane or the view's borders, some
// reach far into the guard band.
scene::Scene ClippingSoup(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Scene s = testing::MakeScene(80, 60, LookDownZ());
  s.camera.far = 12.0;
  scene::Mesh m;
  for (int t = 0; t < 40; ++t) {
    const double reach = (t % 8 == 0) ? 3000.0 : 6.0;
    glm::dvec3 v[3];
    for (glm::dvec3& p : v) p = glm::dvec3(u(rng) * reach, u(rng) * reach, -6.0 + 8.0 * u(rng));
    testing::AddTriangle(m, v[0], v[1], v[2]);
  }
  testing::AddInstance(s, m, glm::dmat4(1.0));
  return s;
}

TEST_P(RasterBits, ClippedRandomTrianglesMatchRayCasting) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    for (Precision precision : {Precision::kExact, Precision::kFast}) {
      const scene::Scene s = ClippingSoup(seed);
      RenderOptions options;
      options.subpixel_bits = GetParam();
      options.cull = kCullNone;
      options.precision = precision;
      VisibilityBuffer vis;
      Stats stats;
      RasterizeReference(s, options, testing::FourSamples(), vis, stats);
      EXPECT_GT(stats.counts["triangles.clipped"], 10);
      const Agreement a = Compare(s, options, vis);
      EXPECT_EQ(a.unexplained, 0) << "seed " << seed;
      EXPECT_GT(a.covered, 80 * 60 * 4 / 2) << "seed " << seed;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Raster, RasterBits, ::testing::Values(4, 8, 12, 16),
                         [](const auto& info) { return "bits" + std::to_string(info.param); });

}  // namespace
}  // namespace tessera::raster
