// Watertightness: a closed mesh seen from outside is crossed by every
// sample's ray as often front-facing as back-facing (the lecture's
// back-face argument), so the front and back coverage counts must be equal
// at every sample, and at most 1 for convex meshes unless snapping flipped
// a silhouette sliver. Cubes, UV spheres, random convex ellipsoids and a
// torus, randomly rotated and placed.
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>
#include <utility>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include "raster/detail/fixed.h"
#include "raster/raster.h"
#include "raster/test_oracle.h"

namespace tessera::raster {
namespace {

struct MeshBuilder {
  scene::Mesh mesh;
  std::uint32_t Vertex(glm::dvec3 p) {
    mesh.x.push_back(static_cast<float>(p.x));
    mesh.y.push_back(static_cast<float>(p.y));
    mesh.z.push_back(static_cast<float>(p.z));
    return static_cast<std::uint32_t>(mesh.x.size() - 1);
  }
  void Face(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    mesh.indices.insert(mesh.indices.end(), {a, b, c});
  }
};

// Unit cube, counter-clockwise seen from outside.
scene::Mesh Cube() {
  MeshBuilder b;
  for (int i = 0; i < 8; ++i) b.Vertex(glm::dvec3(i & 1, (i >> 1) & 1, (i >> 2) & 1) - 0.5);
  const std::uint32_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                     {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    b.Face(q[0], q[1], q[2]);
    b.Face(q[0], q[2], q[3]);
  }
  return b.mesh;
}

// UV sphere: rings of `slices` vertices between two poles, outward winding.
scene::Mesh UvSphere(int stacks, int slices) {
  MeshBuilder b;
  const std::uint32_t north = b.Vertex({0, 1, 0});
  for (int i = 1; i < stacks; ++i) {
    const double theta = M_PI * i / stacks;
    for (int j = 0; j < slices; ++j) {
      const double phi = 2.0 * M_PI * j / slices;
      b.Vertex({std::sin(theta) * std::cos(phi), std::cos(theta),
                -std::sin(theta) * std::sin(phi)});
    }
  }
  const std::uint32_t south = b.Vertex({0, -1, 0});
  const auto ring = [slices](int i, int j) {
    return static_cast<std::uint32_t>(1 + (i - 1) * slices + (j % slices));
  };
  for (int j = 0; j < slices; ++j) {
    b.Face(north, ring(1, j), ring(1, j + 1));
    b.Face(south, ring(stacks - 1, j + 1), ring(stacks - 1, j));
    for (int i = 1; i + 1 < stacks; ++i) {
      b.Face(ring(i, j), ring(i + 1, j), ring(i + 1, j + 1));
      b.Face(ring(i, j), ring(i + 1, j + 1), ring(i, j + 1));
    }
  }
  return b.mesh;
}

// An octahedron subdivided `levels` times, pushed onto the unit sphere and
// then scaled to an ellipsoid: the points lie on a sphere, so the
// triangulation is their convex hull, and the affine scaling keeps it so.
scene::Mesh Ellipsoid(int levels, glm::dvec3 radii) {
  std::vector<glm::dvec3> v = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::vector<glm::uvec3> f = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                               {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<unsigned, unsigned>, unsigned> mid;
    const auto midpoint = [&](unsigned a, unsigned b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back(glm::normalize(v[a] + v[b]));
      return mid[key] = static_cast<unsigned>(v.size() - 1);
    };
    std::vector<glm::uvec3> next;
    for (const glm::uvec3& t : f) {
      const unsigned ab = midpoint(t.x, t.y), bc = midpoint(t.y, t.z), ca = midpoint(t.z, t.x);
      next.insert(next.end(), {{t.x, ab, ca}, {ab, t.y, bc}, {ca, bc, t.z}, {ab, bc, ca}});
    }
    f = next;
  }
  MeshBuilder b;
  for (const glm::dvec3& p : v) b.Vertex(p * radii);
  for (const glm::uvec3& t : f) b.Face(t.x, t.y, t.z);
  return b.mesh;
}

scene::Mesh Torus(double major, double minor, int rings, int sides) {
  MeshBuilder b;
  for (int i = 0; i < rings; ++i) {
    const double u = 2.0 * M_PI * i / rings;
    for (int j = 0; j < sides; ++j) {
      const double v = 2.0 * M_PI * j / sides;
      const double r = major + minor * std::cos(v);
      b.Vertex({r * std::cos(u), minor * std::sin(v), -r * std::sin(u)});
    }
  }
  const auto at = [rings, sides](int i, int j) {
    return static_cast<std::uint32_t>((i % rings) * sides + (j % sides));
  };
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < sides; ++j) {
      b.Face(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      b.Face(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  }
  return b.mesh;
}

// Checks that every face's outward normal (counter-clockwise) has the whole
// mesh behind or on its plane, so the mesh is convex and outward.
bool IsConvexOutward(const scene::Mesh& m) {
  const auto p = [&m](std::uint32_t i) { return glm::dvec3(m.x[i], m.y[i], m.z[i]); };
  for (std::size_t t = 0; t < m.num_triangles(); ++t) {
    const glm::dvec3 a = p(m.indices[3 * t]), b = p(m.indices[3 * t + 1]);
    const glm::dvec3 n = glm::normalize(glm::cross(b - a, p(m.indices[3 * t + 2]) - a));
    for (std::size_t i = 0; i < m.num_vertices(); ++i) {
      if (glm::dot(n, p(static_cast<std::uint32_t>(i)) - a) > 1e-6) return false;
    }
  }
  return true;
}

struct Placement {
  glm::dmat4 model;
  double distance;
};

// A random rotation, scale and position in front of a camera at the origin
// looking down -z, with the mesh's bounding sphere (radius <= `radius`)
// entirely beyond the near plane.
Placement RandomPlacement(std::mt19937_64& rng, double radius, double near) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), dist(1.5, 8.0);
  const glm::dvec3 axis = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)) + 1e-3);
  const double distance = std::max(dist(rng), radius + near + 0.1);
  glm::dmat4 model = glm::translate(glm::dmat4(1.0), glm::dvec3(u(rng) * 0.4 * distance,
                                                                 u(rng) * 0.3 * distance,
                                                                 -distance));
  model = glm::rotate(model, M_PI * u(rng), axis);
  return {model, distance};
}

// Snapped bounding boxes of the triangles whose winding snapping reversed
// (or made zero): near the silhouette such a sliver folds over its
// neighbours, so a convex mesh may cover a sample twice from one side there.
// Projected with the test's own camera math, snapped with the grid's rule.
std::vector<std::array<detail::FixedPoint, 2>> FlippedBoxes(const scene::Scene& s, int bits) {
  const testing::CameraRays cam(s);
  std::vector<std::array<detail::FixedPoint, 2>> boxes;
  for (const testing::OracleTriangle& t : testing::ViewTriangles(s, cam)) {
    glm::dvec2 p[3];
    detail::FixedPoint f[3];
    for (int k = 0; k < 3; ++k) {
      p[k] = glm::dvec2((t.v[k].x / (cam.a * t.v[k].z) + 1.0) * 0.5 * cam.width,
                        (1.0 - t.v[k].y / (cam.b * t.v[k].z)) * 0.5 * cam.height);
      f[k] = {detail::SnapToFixed(p[k].x, bits), detail::SnapToFixed(p[k].y, bits)};
    }
    const double area =
        (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[1].y - p[0].y) * (p[2].x - p[0].x);
    const std::int64_t snapped = detail::TwiceSignedArea(f[0], f[1], f[2]);
    if ((area > 0) == (snapped > 0) && (area < 0) == (snapped < 0)) continue;
    boxes.push_back({detail::FixedPoint{std::min({f[0].x, f[1].x, f[2].x}),
                                        std::min({f[0].y, f[1].y, f[2].y})},
                     detail::FixedPoint{std::max({f[0].x, f[1].x, f[2].x}),
                                        std::max({f[0].y, f[1].y, f[2].y})}});
  }
  return boxes;
}

// Renders coverage counts and checks front == back everywhere and, for
// convex meshes, at most one triangle per side except inside the box of a
// flipped sliver; returns the number of covered samples.
int CheckWatertight(const scene::Mesh& mesh, const glm::dmat4& model, bool convex, int bits,
                    const std::string& what) {
  scene::Camera camera;
  camera.eye = glm::dvec3(0.0);
  camera.target = glm::dvec3(0, 0, -1);
  camera.fov_y_deg = 50.0;
  camera.near = 0.1;
  camera.far = 100.0;
  scene::Scene s = testing::MakeScene(96, 72, camera);
  testing::AddInstance(s, mesh, model);
  RenderOptions options;
  options.subpixel_bits = bits;
  options.cull = kCullFrustum | kCullSmall;
  const SamplePattern pattern = testing::FourSamples();
  CoverageCounts counts;
  Stats stats;
  CountCoverage(s, options, pattern, counts, stats);
  EXPECT_EQ(stats.counts["triangles.clipped"], 0) << what;
  const auto flipped = FlippedBoxes(s, bits);
  int covered = 0;
  for (int y = 0; y < s.height; ++y) {
    for (int x = 0; x < s.width; ++x) {
      for (int k = 0; k < pattern.count(); ++k) {
        const std::size_t i = counts.Index(x, y, k);
        EXPECT_EQ(counts.front[i], counts.back[i]) << what << " sample " << x << "," << y;
        covered += counts.front[i] > 0;
        if (!convex || counts.front[i] <= 1) continue;
        const glm::dvec2 p = glm::dvec2(x, y) + pattern.offsets[k];
        const detail::FixedPoint f{detail::SnapToFixed(p.x, bits), detail::SnapToFixed(p.y, bits)};
        const bool explained = std::any_of(flipped.begin(), flipped.end(), [&f](const auto& b) {
          return b[0].x <= f.x && f.x <= b[1].x && b[0].y <= f.y && f.y <= b[1].y;
        });
        EXPECT_TRUE(explained) << what << ": " << counts.front[i] << " front faces at " << x
                               << "," << y << "," << k << " and no flipped sliver there";
        if (::testing::Test::HasFailure()) return covered;
      }
    }
  }
  return covered;
}

TEST(Raster, ClosedConvexMeshesCoverEachSampleOncePerSide) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> radius(0.3, 1.2);
  const scene::Mesh cube = Cube(), sphere = UvSphere(12, 20);
  ASSERT_TRUE(IsConvexOutward(cube));
  ASSERT_TRUE(IsConvexOutward(sphere));
  for (int trial = 0; trial < 60; ++trial) {
    const scene::Mesh ellipsoid = Ellipsoid(2, {radius(rng), radius(rng), radius(rng)});
    ASSERT_TRUE(IsConvexOutward(ellipsoid));
    const int bits = (trial % 3 == 0) ? 4 : (trial % 3 == 1) ? 8 : 16;
    const scene::Mesh* meshes[] = {&cube, &sphere, &ellipsoid};
    for (int k = 0; k < 3; ++k) {
      const Placement p = RandomPlacement(rng, 1.2 * std::sqrt(3.0), 0.1);
      const std::string what = "trial " + std::to_string(trial) + " mesh " + std::to_string(k) +
                               " bits " + std::to_string(bits);
      const int covered = CheckWatertight(*meshes[k], p.model, true, bits, what);
      if (HasFailure()) return;
      EXPECT_GT(covered, 0) << what;
    }
  }
}

TEST(Raster, ClosedNonConvexMeshHasEqualFrontAndBackCoverage) {
  std::mt19937_64 rng(7);
  const scene::Mesh torus = Torus(1.0, 0.35, 24, 12);
  for (int trial = 0; trial < 30; ++trial) {
    const Placement p = RandomPlacement(rng, 1.35, 0.1);
    const int bits = (trial % 2 == 0) ? 4 : 8;
    const std::string what = "torus trial " + std::to_string(trial);
    const int covered = CheckWatertight(torus, p.model, false, bits, what);
    if (HasFailure()) return;
    EXPECT_GT(covered, 0) << what;
  }
}

TEST(Raster, MeshCutByNearFarAndGuardBandStaysWatertight) {
  // A jittered grid over the floor y = -1, from behind the eye to beyond the
  // far plane and ±1000 to the sides: triangles are clipped by near, far and
  // (at 12 and 16 bits) the guard band. Shared clipped edges must still cover
  // each sample exactly once wherever the floor is seen.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  constexpr int kCells = 12;
  constexpr double kHalf = 1000.0;
  MeshBuilder b;
  for (int i = 0; i <= kCells; ++i) {
    for (int j = 0; j <= kCells; ++j) {
      const bool rim = i == 0 || j == 0 || i == kCells || j == kCells;
      const double x = (2.0 * (i + (rim ? 0.0 : jitter(rng))) / kCells - 1.0) * kHalf;
      const double z = (2.0 * (j + (rim ? 0.0 : jitter(rng))) / kCells - 1.0) * kHalf;
      b.Vertex({x, -1.0, z});
    }
  }
  const auto at = [](int i, int j) { return static_cast<std::uint32_t>(i * (kCells + 1) + j); };
  for (int i = 0; i < kCells; ++i) {
    for (int j = 0; j < kCells; ++j) {  // counter-clockwise seen from above
      b.Face(at(i, j), at(i, j + 1), at(i + 1, j + 1));
      b.Face(at(i, j), at(i + 1, j + 1), at(i + 1, j));
    }
  }
  scene::Camera camera;
  camera.eye = glm::dvec3(0.0);
  camera.target = glm::dvec3(0, -0.15, -1);
  camera.near = 0.1;
  camera.far = 60.0;
  scene::Scene s = testing::MakeScene(96, 72, camera);
  testing::AddInstance(s, b.mesh, glm::dmat4(1.0));
  const testing::CameraRays cam(s);
  const glm::dvec3 normal = glm::normalize(cam.ToView({0, 1, 0}) - cam.ToView({0, 0, 0}));
  const glm::dvec3 on_floor = cam.ToView({0, -1, 0});
  const SamplePattern pattern = testing::FourSamples();
  for (int bits : {4, 8, 12, 16}) {
    RenderOptions options;
    options.subpixel_bits = bits;
    options.cull = kCullNone;
    CoverageCounts counts;
    Stats stats;
    CountCoverage(s, options, pattern, counts, stats);
    EXPECT_GT(stats.counts["triangles.clipped"], 10);
    int seen = 0;
    for (int y = 0; y < s.height; ++y) {
      for (int x = 0; x < s.width; ++x) {
        for (int k = 0; k < pattern.count(); ++k) {
          const std::size_t i = counts.Index(x, y, k);
          ASSERT_EQ(counts.back[i], 0u);
          ASSERT_LE(counts.front[i], 1u) << "bits " << bits << " at " << x << "," << y;
          // The floor plane is seen where the ray meets it within [near, far];
          // skip samples within the edge band of the near and far lines.
          const glm::dvec2 p = glm::dvec2(x, y) + pattern.offsets[k];
          const glm::dvec3 dir = cam.ViewDir(p);
          const double w = glm::dot(normal, on_floor) / glm::dot(normal, dir);
          bool near_boundary = false;
          for (double plane_w : {cam.near, cam.far}) {
            near_boundary |= testing::AffineLineDistance(cam, normal * plane_w,
                                                         glm::dot(normal, on_floor), p) <=
                             testing::EdgeBand(bits);
          }
          if (near_boundary) continue;
          const bool floor = w >= cam.near && w <= cam.far;
          ASSERT_EQ(counts.front[i], floor ? 1u : 0u) << "bits " << bits << " at " << x << ","
                                                      << y << "," << k;
          seen += floor;
        }
      }
    }
    EXPECT_GT(seen, 96 * 72);
  }
}

}  // namespace
}  // namespace tessera::raster
