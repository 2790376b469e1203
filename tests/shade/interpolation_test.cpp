// Shading of rasterized frames against analytic answers: Gouraud colours on
// a plane at a grazing angle follow the world-space (perspective-correct)
// interpolation of the ray's hit point and not the screen-affine one; Phong
// with a point light matches the exact lighting of that hit point; Phong's
// highlight on a sphere sits at the analytic mirror point; every mode gives
// the same bytes twice and for any thread count.
#include <cmath>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include "raster/raster.h"
#include "scene/scene.h"
#include "shade/shade.h"

namespace tessera::shade {
namespace {

VisibilityBuffer Rasterize(const scene::Scene& s, const SamplePattern& pattern) {
  VisibilityBuffer b;
  Stats stats;
  RenderOptions options;
  options.depth = DepthFormat::kF32;
  // 16 sub-pixel bits: at the floor's far corner a 1/512 px snap moves the
  // vertex ~1 unit in depth (dy/dz = f·0.25/z² ≈ 0.002 px per unit at z = 80),
  // which would hide the interpolation behind the snapping.
  options.subpixel_bits = 16;
  raster::RasterizeReference(s, options, pattern, b, stats);
  return b;
}

/// The world-space ray through screen point (sx, sy): origin the eye.
glm::dvec3 RayDirection(const scene::Scene& s, double sx, double sy) {
  const glm::dmat4 clip_from_world =
      scene::ProjectionMatrix(s.camera, double(s.width) / s.height, DepthFormat::kF32) *
      scene::ViewMatrix(s.camera);
  const glm::dvec4 ndc(2.0 * sx / s.width - 1.0, 1.0 - 2.0 * sy / s.height, 0.5, 1.0);
  const glm::dvec4 world = glm::inverse(clip_from_world) * ndc;
  return glm::normalize(glm::dvec3(world) / world.w - s.camera.eye);
}

/// World barycentrics of p (in the plane y = 0) in triangle (a, b, c).
glm::dvec3 PlaneBarycentrics(glm::dvec3 p, glm::dvec3 a, glm::dvec3 b, glm::dvec3 c) {
  auto area = [](glm::dvec3 u, glm::dvec3 v, glm::dvec3 w) {
    return (v.x - u.x) * (w.z - u.z) - (w.x - u.x) * (v.z - u.z);
  };
  const double total = area(a, b, c);
  return {area(p, b, c) / total, area(a, p, c) / total, area(a, b, p) / total};
}

/// A floor triangle y = 0 reaching from 0.5 to 80 units ahead of an eye 0.25
/// above it: depth varies 160×, so screen-affine interpolation is far off.
struct GrazingFloor {
  glm::dvec3 p[3] = {{-20, 0, -0.5}, {20, 0, -0.5}, {0, 0, -80}};
  scene::Scene scene;
  explicit GrazingFloor(const std::vector<glm::dvec3>& normals) {
    scene.width = 96;
    scene.height = 64;
    scene.camera.eye = {0, 0.25, 0};
    scene.camera.target = {0, 0, -10};
    scene.camera.fov_y_deg = 60;
    scene.ambient = glm::dvec3(0.0);
    scene::Mesh mesh;
    for (int k = 0; k < 3; ++k) {
      mesh.x.push_back(float(p[k].x));
      mesh.y.push_back(float(p[k].y));
      mesh.z.push_back(float(p[k].z));
      mesh.nx.push_back(float(normals[k].x));
      mesh.ny.push_back(float(normals[k].y));
      mesh.nz.push_back(float(normals[k].z));
    }
    mesh.indices = {0, 1, 2};
    scene.meshes.push_back(mesh);
    scene::Material m;
    m.color = {1, 1, 1};
    m.ka = 0;
    scene.instances.push_back({0, glm::dmat4(1.0), m});
  }
  /// The floor point seen at the centre of pixel (x, y).
  glm::dvec3 Hit(int x, int y) const {
    const glm::dvec3 d = RayDirection(scene, x + 0.5, y + 0.5);
    return scene.camera.eye + d * (-scene.camera.eye.y / d.y);
  }
  /// Screen position of corner k.
  glm::dvec3 Screen(int k) const {
    const glm::dmat4 m = scene::ProjectionMatrix(scene.camera, 1.5, DepthFormat::kF32) *
                         scene::ViewMatrix(scene.camera);
    const glm::dvec4 c = m * glm::dvec4(p[k], 1.0);
    const glm::dvec2 s = scene::ClipToScreen(c.x, c.y, c.w, scene.width, scene.height);
    return {s.x, 0.0, s.y};  // in the xz slots, for PlaneBarycentrics
  }
};

TEST(Shade, GouraudInterpolationIsPerspectiveCorrectOnAGrazingPlane) {
  // L = +y; vertex intensities n_k·L differ strongly across the floor.
  const std::vector<glm::dvec3> n = {glm::normalize(glm::dvec3(0, 1, 0)),
                                     glm::normalize(glm::dvec3(1, 0.2, 0)),
                                     glm::normalize(glm::dvec3(0, 1, -3))};
  GrazingFloor floor(n);
  floor.scene.lights = {scene::Light{}};  // directional, travelling along -y
  const Image image = Shade(Rasterize(floor.scene, SamplePattern::Center()), floor.scene,
                            Shading::kGouraud);
  const glm::dvec3 vertex_i(n[0].y, n[1].y, n[2].y);
  int covered = 0;
  double worst = 0.0, worst_affine = 0.0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      if (image.at(x, y).a != 1.0f) continue;
      ++covered;
      const glm::dvec3 world = PlaneBarycentrics(floor.Hit(x, y), floor.p[0], floor.p[1],
                                                 floor.p[2]);
      const glm::dvec3 affine = PlaneBarycentrics({x + 0.5, 0, y + 0.5}, floor.Screen(0),
                                                  floor.Screen(1), floor.Screen(2));
      worst = std::fmax(worst, std::fabs(image.at(x, y).r - glm::dot(world, vertex_i)));
      worst_affine =
          std::fmax(worst_affine, std::fabs(image.at(x, y).r - glm::dot(affine, vertex_i)));
    }
  }
  EXPECT_GT(covered, 1000);
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT(worst_affine, 0.05) << "the scene does not tell perspective from affine";
}

TEST(Shade, PhongWithAPointLightMatchesTheExactHitPoint) {
  const glm::dvec3 up(0, 1, 0);
  GrazingFloor floor({up, up, up});
  scene::Light lamp;
  lamp.kind = scene::Light::Kind::kPoint;
  lamp.position = {1.5, 0.4, -4.0};
  floor.scene.lights = {lamp};
  const Image image =
      Shade(Rasterize(floor.scene, SamplePattern::Center()), floor.scene, Shading::kPhong);
  double worst = 0.0;
  int covered = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      if (image.at(x, y).a != 1.0f) continue;
      ++covered;
      const double expected = glm::normalize(lamp.position - floor.Hit(x, y)).y;
      worst = std::fmax(worst, std::fabs(image.at(x, y).g - expected));
    }
  }
  EXPECT_GT(covered, 1000);
  EXPECT_LT(worst, 1e-5);
}

TEST(Shade, PhongHighlightOnASphereIsAtTheMirrorPoint) {
  for (bool file_normals : {true, false}) {
    scene::Scene s;
    s.width = s.height = 200;
    s.camera.eye = {0, 0, 4};
    s.meshes.push_back(scene::Generate({"sphere", 20000, 1}));
    if (!file_normals) s.meshes[0].nx.clear(), s.meshes[0].ny.clear(), s.meshes[0].nz.clear();
    scene::Material m;
    m.ka = m.kd = 0.0f;
    m.ks = 1.0f;
    m.shininess = 400.0f;
    s.instances.push_back({0, glm::dmat4(1.0), m});
    const glm::dvec3 to_light = glm::normalize(glm::dvec3(1, 1.5, 1));
    s.lights = {scene::Light{}};
    s.lights[0].direction = -to_light;
    const Image image = Shade(Rasterize(s, SamplePattern::Center()), s, Shading::kPhong);
    // The mirror point P of the unit sphere: its normal P bisects L and the
    // direction to the eye; a fixed-point iteration converges (contraction).
    glm::dvec3 p = glm::normalize(to_light + glm::dvec3(0, 0, 1));
    for (int i = 0; i < 100; ++i) p = glm::normalize(to_light + glm::normalize(s.camera.eye - p));
    const glm::dmat4 m_clip =
        scene::ProjectionMatrix(s.camera, 1.0, DepthFormat::kF32) * scene::ViewMatrix(s.camera);
    const glm::dvec4 c = m_clip * glm::dvec4(p, 1.0);
    const glm::dvec2 expected = scene::ClipToScreen(c.x, c.y, c.w, s.width, s.height);
    int best_x = 0, best_y = 0;
    for (int y = 0; y < s.height; ++y) {
      for (int x = 0; x < s.width; ++x) {
        if (image.at(x, y).r > image.at(best_x, best_y).r) best_x = x, best_y = y;
      }
    }
    EXPECT_GT(image.at(best_x, best_y).r, 0.97f);
    EXPECT_NEAR(best_x + 0.5, expected.x, 1.0) << file_normals;
    EXPECT_NEAR(best_y + 0.5, expected.y, 1.0) << file_normals;
  }
}

TEST(Shade, EveryModeIsDeterministicForAnyThreadCount) {
  scene::Scene s;
  s.width = 150;
  s.height = 90;
  s.meshes.push_back(scene::Generate({"sphere", 3000, 1}));
  s.meshes.push_back(scene::Generate({"cube", 0, 1}));
  scene::Material shiny;
  shiny.ks = 0.6f;
  s.instances.push_back({0, glm::translate(glm::dmat4(1.0), {-0.6, 0, 0}), shiny});
  s.instances.push_back(
      {1, glm::rotate(glm::translate(glm::dmat4(1.0), {0.7, 0, 0}), 0.7, {1, 1, 0}), {}});
  s.lights.push_back(s.lights[0]);
  s.lights.back().kind = scene::Light::Kind::kPoint;
  s.lights.back().position = {1, 2, 2};
  const SamplePattern four{{{0.25, 0.25}, {0.75, 0.25}, {0.25, 0.75}, {0.75, 0.75}}};
  const VisibilityBuffer b = Rasterize(s, four);
  for (Shading shading : {Shading::kNone, Shading::kAmbient, Shading::kFlat, Shading::kGouraud,
                          Shading::kPhong}) {
    ShadeOptions options;
    options.shading = shading;
    options.threads = 1;
    const Image serial = Shade(b, s, options);
    for (int threads : {1, 2, 3, 0}) {
      options.threads = threads;
      EXPECT_EQ(Shade(b, s, options).pixels, serial.pixels)
          << ToString(shading) << " threads " << threads;
    }
  }
}

}  // namespace
}  // namespace tessera::shade
