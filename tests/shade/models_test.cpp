// Lit models on hand-built buffers: Gouraud and Phong agree bit for bit at
// the vertices and (to rounding) where lighting is linear; flat follows the
// local model with world and point lights; computed vertex normals follow the
// lecture's average or the area weighting; malformed input is an Error.
#include <cmath>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "scene/scene.h"
#include "shade/shade.h"

namespace tessera::shade {
namespace {

/// A scene with one mesh of the given triangles (vertex per corner), normals
/// per corner when given, one instance, camera at (0, 0, 5) looking down -z.
scene::Scene OneMesh(const std::vector<glm::dvec3>& corners,
                     const std::vector<glm::dvec3>& normals, const scene::Material& material) {
  scene::Scene s;
  s.camera.eye = {0, 0, 5};
  scene::Mesh mesh;
  for (std::size_t i = 0; i < corners.size(); ++i) {
    mesh.indices.push_back(static_cast<std::uint32_t>(i));
    mesh.x.push_back(static_cast<float>(corners[i].x));
    mesh.y.push_back(static_cast<float>(corners[i].y));
    mesh.z.push_back(static_cast<float>(corners[i].z));
    if (normals.empty()) continue;
    mesh.nx.push_back(static_cast<float>(normals[i].x));
    mesh.ny.push_back(static_cast<float>(normals[i].y));
    mesh.nz.push_back(static_cast<float>(normals[i].z));
  }
  s.meshes.push_back(mesh);
  s.instances.push_back({0, glm::dmat4(1.0), material});
  return s;
}

/// One sample per pixel, pixel i showing triangle 0 at barycentrics b[i].
VisibilityBuffer AtBarycentrics(const std::vector<glm::vec2>& b) {
  VisibilityBuffer buffer;
  buffer.Reset(static_cast<int>(b.size()), 1, SamplePattern::Center(), DepthFormat::kF32);
  for (std::size_t i = 0; i < b.size(); ++i) {
    buffer.mesh_id[i] = 0;
    buffer.prim_id[i] = 0;
    buffer.b1[i] = b[i].x;
    buffer.b2[i] = b[i].y;
  }
  return buffer;
}

scene::Light Directional(glm::dvec3 direction, double intensity) {
  scene::Light l;
  l.direction = direction;
  l.intensity = intensity;
  return l;
}

scene::Light Point(glm::dvec3 position, double intensity) {
  scene::Light l;
  l.kind = scene::Light::Kind::kPoint;
  l.position = position;
  l.intensity = intensity;
  return l;
}

glm::dvec3 RandomUnit(std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  return glm::normalize(glm::dvec3(g(rng), g(rng), g(rng)));
}

TEST(Shade, GouraudAndPhongAgreeExactlyAtVertices) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Material m;
  m.ka = 0.3f, m.kd = 0.7f, m.ks = 0.9f, m.shininess = 20.0f, m.color = {0.9f, 0.5f, 0.2f};
  int interior_differs = 0;
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<glm::dvec3> p, n;
    for (int k = 0; k < 3; ++k) {
      p.push_back({u(rng), u(rng), u(rng)});
      n.push_back(RandomUnit(rng));
    }
    scene::Scene s = OneMesh(p, n, m);
    s.lights = {Directional(RandomUnit(rng), 0.8), Point(3.0 * RandomUnit(rng), 0.6)};
    const VisibilityBuffer b = AtBarycentrics({{0, 0}, {1, 0}, {0, 1}, {0.3f, 0.3f}});
    const Image gouraud = Shade(b, s, Shading::kGouraud);
    const Image phong = Shade(b, s, Shading::kPhong);
    for (int v = 0; v < 3; ++v) EXPECT_EQ(gouraud.at(v, 0), phong.at(v, 0)) << trial << " " << v;
    interior_differs += gouraud.at(3, 0) != phong.at(3, 0);
  }
  // Inside, the models differ unless lighting is linear, so the equality at
  // the vertices is not that of two identical computations.
  EXPECT_GT(interior_differs, 25);
}

TEST(Shade, GouraudEqualsPhongWhereLightingIsLinear) {
  // One normal for the whole face and a directional light without specular:
  // the model is constant over the face, so interpolating it changes nothing.
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> b(0.0f, 0.5f);
  scene::Material m;
  m.ka = 0.2f, m.kd = 0.8f, m.color = {0.3f, 0.6f, 0.9f};
  for (int trial = 0; trial < 20; ++trial) {
    const glm::dvec3 n = RandomUnit(rng);
    scene::Scene s = OneMesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {n, n, n}, m);
    s.lights = {Directional(RandomUnit(rng), 1.0)};
    std::vector<glm::vec2> samples;
    for (int i = 0; i < 16; ++i) samples.push_back({b(rng), b(rng)});
    const VisibilityBuffer buffer = AtBarycentrics(samples);
    const Image gouraud = Shade(buffer, s, Shading::kGouraud);
    const Image phong = Shade(buffer, s, Shading::kPhong);
    // The face (normal +z) is seen from its front, so n is used as given.
    const double lambert = std::fmax(0.0, glm::dot(n, -s.lights[0].direction));
    for (int i = 0; i < 16; ++i) {
      for (int c = 0; c < 3; ++c) {
        const double expected = m.color[c] * (0.2 * 0.15 + 0.8 * lambert);
        EXPECT_NEAR(gouraud.at(i, 0)[c], expected, 1e-6);
        EXPECT_NEAR(phong.at(i, 0)[c], gouraud.at(i, 0)[c], 1e-6);
      }
    }
  }
}

TEST(Shade, FlatFollowsTheLocalModelWithWorldAndPointLights) {
  scene::Material m;
  m.ka = 0.5f, m.kd = 0.25f, m.ks = 0.0f, m.color = {1.0f, 0.5f, 0.25f};
  // Triangle in the plane z = 0, normal +z, centroid (1/3, 1/3, 0).
  scene::Scene s = OneMesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {}, m);
  s.ambient = {0.2, 0.2, 0.2};
  const glm::dvec3 centroid(1.0 / 3.0, 1.0 / 3.0, 0.0);
  const glm::dvec3 point(2.0, -1.0, 3.0);
  s.lights = {Directional({0, 0, -1}, 2.0), Point(point, 1.5), Directional({0, 0, 1}, 7.0)};
  const double point_lambert = glm::normalize(point - centroid).z;
  const double intensity = 0.5 * 0.2 + 0.25 * (2.0 + 1.5 * point_lambert);  // last light is behind
  const Image image = Shade(AtBarycentrics({{0.1f, 0.2f}}), s, Shading::kFlat);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(image.at(0, 0)[c], m.color[c] * intensity, 1e-6);
  s.lights.clear();  // only ambient is left
  const Image dark = Shade(AtBarycentrics({{0.1f, 0.2f}}), s, Shading::kFlat);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(dark.at(0, 0)[c], m.color[c] * 0.5 * 0.2, 1e-7);
}

TEST(Shade, PhongUsesTheFileNormalsTurnedToTheEye) {
  scene::Material m;
  m.ka = 0.0f, m.kd = 1.0f, m.color = {1.0f, 1.0f, 1.0f};
  const glm::dvec3 tilted = glm::normalize(glm::dvec3(1, 0, 1));
  for (bool reversed : {false, true}) {
    // Both windings show the side of normal +z's half-space to the eye; the
    // file's normal −tilted on the far side is turned back to +tilted.
    const std::vector<glm::dvec3> corners =
        reversed ? std::vector<glm::dvec3>{{0, 0, 0}, {0, 1, 0}, {1, 0, 0}}
                 : std::vector<glm::dvec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    const glm::dvec3 n = reversed ? -tilted : tilted;
    scene::Scene s = OneMesh(corners, {n, n, n}, m);
    s.ambient = glm::dvec3(0.0);
    s.lights = {Directional({-1, 0, 0}, 1.0)};  // travelling along -x: L = +x
    const Image image = Shade(AtBarycentrics({{0.2f, 0.3f}}), s, Shading::kPhong);
    EXPECT_NEAR(image.at(0, 0).r, tilted.x, 1e-6) << reversed;
  }
}

scene::Mesh FromCorners(const std::vector<glm::dvec3>& p, const std::vector<std::uint32_t>& idx) {
  scene::Mesh mesh;
  for (const glm::dvec3& v : p) {
    mesh.x.push_back(static_cast<float>(v.x));
    mesh.y.push_back(static_cast<float>(v.y));
    mesh.z.push_back(static_cast<float>(v.z));
  }
  mesh.indices = idx;
  return mesh;
}

glm::dvec3 NormalOf(const VertexNormals& n, std::size_t i) { return {n.x[i], n.y[i], n.z[i]}; }

TEST(Shade, VertexNormalsAverageFacesOrWeighByArea) {
  // Vertex 0 joins a large face in z = 0 (normal +z, area 50) and a small one
  // in y = 0 (normal +y, area 0.005).
  const scene::Mesh mesh = FromCorners(
      {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0.1, 0, 0}, {0, 0, 0.1}}, {0, 1, 2, 0, 4, 3});
  // Face 2: cross((0,0,0.1), (0.1,0,0)) = (0, 0.01, 0): normal +y.
  const VertexNormals average = ComputeVertexNormals(mesh, NormalWeighting::kAverage);
  const VertexNormals area = ComputeVertexNormals(mesh, NormalWeighting::kArea);
  const glm::dvec3 bisector = glm::normalize(glm::dvec3(0, 1, 1));
  EXPECT_NEAR(glm::distance(NormalOf(average, 0), bisector), 0.0, 1e-6);
  const glm::dvec3 weighted = glm::normalize(glm::dvec3(0, 0.01, 100));
  EXPECT_NEAR(glm::distance(NormalOf(area, 0), weighted), 0.0, 1e-6);
  EXPECT_NEAR(glm::distance(NormalOf(average, 1), glm::dvec3(0, 0, 1)), 0.0, 1e-7);
  EXPECT_NEAR(glm::distance(NormalOf(area, 4), glm::dvec3(0, 1, 0)), 0.0, 1e-7);
}

TEST(Shade, ComputedNormalsOfASphereApproachItsRadii) {
  for (NormalWeighting w : {NormalWeighting::kAverage, NormalWeighting::kArea}) {
    scene::Mesh sphere = scene::Generate({"sphere", 5000, 1});
    const VertexNormals n = ComputeVertexNormals(sphere, w);
    double worst = 0.0;
    for (std::size_t i = 0; i < sphere.num_vertices(); ++i) {
      const glm::dvec3 radius = glm::normalize(glm::dvec3(sphere.x[i], sphere.y[i], sphere.z[i]));
      EXPECT_NEAR(glm::length(NormalOf(n, i)), 1.0, 1e-6);
      worst = std::fmax(worst, std::acos(std::fmin(1.0, glm::dot(NormalOf(n, i), radius))));
    }
    // ~50 stacks: faces are ~0.06 rad apart; symmetric neighbourhoods cancel
    // the first-order error, poles included.
    EXPECT_LT(worst, 0.02) << static_cast<int>(w);
  }
}

TEST(Shade, DegenerateFacesAddNoNormal) {
  // Face 1 repeats a vertex: zero area, no direction; vertex 3 it alone uses.
  const scene::Mesh mesh =
      FromCorners({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}}, {0, 1, 2, 0, 3, 3});
  for (NormalWeighting w : {NormalWeighting::kAverage, NormalWeighting::kArea}) {
    const VertexNormals n = ComputeVertexNormals(mesh, w);
    EXPECT_EQ(NormalOf(n, 0), glm::dvec3(0, 0, 1));
    EXPECT_EQ(NormalOf(n, 3), glm::dvec3(0, 0, 0));
  }
}

TEST(Shade, MalformedNormalsAndBarycentricsAreErrors) {
  scene::Scene s = OneMesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}},
                           scene::Material{});
  s.meshes[0].nx.pop_back();
  const VisibilityBuffer b = AtBarycentrics({{0.2f, 0.2f}});
  EXPECT_THROW(Shade(b, s, Shading::kPhong), Error);
  EXPECT_NO_THROW(Shade(b, s, Shading::kFlat));  // flat needs no vertex normals
  VisibilityBuffer nan = b;
  nan.b1[0] = std::nanf("");
  scene::Scene ok = OneMesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {}, scene::Material{});
  EXPECT_THROW(Shade(nan, ok, Shading::kGouraud), Error);
  VisibilityBuffer short_b = b;
  short_b.b2.clear();
  EXPECT_THROW(Shade(short_b, ok, Shading::kPhong), Error);
  scene::Scene bad = ok;
  bad.meshes[0].indices[1] = 7;
  EXPECT_THROW(ComputeVertexNormals(bad.meshes[0], NormalWeighting::kAverage), Error);
  EXPECT_THROW(Shade(b, bad, Shading::kGouraud), Error);
  ShadeOptions negative;
  negative.threads = -1;
  EXPECT_THROW(Shade(b, ok, negative), Error);
}

TEST(Shade, SceneFileAcceptsExactlyTheShadingNames) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("tessera_shade_names_" + std::to_string(::getpid()) + ".json");
  for (const char* name : {"none", "ambient", "flat", "gouraud", "phong", "toon"}) {
    {
      std::ofstream out(path);
      out << R"({"shading": ")" << name << R"(", "meshes": [{"generate": {"kind": "cube"}}]})";
    }
    Stats stats;
    if (ParseShading(name)) {
      EXPECT_EQ(scene::LoadScene(path, {}, stats).shading, name);
    } else {
      EXPECT_THROW(scene::LoadScene(path, {}, stats), Error) << name;
    }
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace tessera::shade
