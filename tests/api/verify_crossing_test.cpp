// Transparent surfaces that cross inside a pixel, against the Embree all-hits
// truth: a scanned mesh's folds in front of an opaque sphere, a soup of
// crossing triangles with a sphere, two interpenetrating shells and two
// near-coincident layers of one mesh, at 1 to 64 samples. The default
// (exact) order verifies with 0 unexplained samples and no sample in the
// wrong order; the zmin order, which sorts a pixel by one depth per
// fragment, composites some samples in the pixel's order instead, and
// verify proves each of those an instance of it (pixel_order: the two
// surfaces' depth intervals over the pixel overlap), so these scenes do
// exercise the crossings.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "api/api.h"

namespace tessera {
namespace {

scene::Scene Empty(int width, int height) {
  scene::Scene s;
  s.width = width;
  s.height = height;
  return s;
}

void Add(scene::Scene& s, scene::Mesh mesh, const glm::dmat4& model, float opacity) {
  s.meshes.push_back(std::move(mesh));
  scene::Instance instance;
  instance.mesh = static_cast<std::uint32_t>(s.meshes.size() - 1);
  instance.model = model;
  instance.material.opacity = opacity;
  s.instances.push_back(instance);
}

glm::dmat4 Scale(double k, double z = 0.0) {
  glm::dmat4 m(k);
  m[3] = glm::dvec4(0.0, 0.0, z, 1.0);
  return m;
}

// The bunny at opacity 0.4 in front of an opaque sphere (its folds cross
// within a pixel).
scene::Scene Bunny(int width, int height) {
  scene::Scene s = Empty(width, height);
  Stats stats;
  Add(s, scene::LoadMesh(std::string(TESSERA_SOURCE_DIR) + "/scenes/meshes/bunny.ply", {}, stats),
      Scale(1.6), 0.4f);
  Add(s, scene::Generate({"sphere", 20000, 1}), Scale(0.8, -2.0), 1.0f);
  return s;
}

// 20 000 random triangles at 0.5 and a sphere at 0.7, seen from below.
scene::Scene Soup(int width, int height) {
  scene::Scene s = Empty(width, height);
  s.camera.eye = {2.1, -1.3, 2.4};
  s.camera.fov_y_deg = 60.0;
  s.camera.near = 0.01;
  s.camera.far = 10.0;
  Add(s, scene::Generate({"soup", 20000, 991}), glm::dmat4(1.0), 0.5f);
  Add(s, scene::Generate({"sphere", 5000, 1}), glm::dmat4(1.0), 0.7f);
  return s;
}

// Two transparent shells that interpenetrate (0.5 and 0.6).
scene::Scene Shells(int width, int height) {
  scene::Scene s = Empty(width, height);
  glm::dmat4 left = Scale(0.8), right = Scale(0.7);
  left[3].x = -0.35;
  right[3].x = 0.4;
  Add(s, scene::Generate({"sphere", 4000, 1}), left, 0.5f);
  Add(s, scene::Generate({"sphere", 3000, 1}), right, 0.6f);
  return s;
}

// One mesh of two layers: a sphere and the same sphere turned by 0.02 rad
// about `axis`, whose facets cross the first one's everywhere a hair apart.
// Turned about y, the layers share the poles: triangles of both that meet
// there and cross are still two surfaces to the truth (its shared-corner
// rule merges hits at the corner only).
scene::Scene Layers(int width, int height, const glm::dvec3& axis) {
  scene::Scene s = Empty(width, height);
  scene::Mesh m = scene::Generate({"sphere", 3000, 1});
  const std::size_t n = m.num_vertices(), t = m.indices.size();
  const double c = std::cos(0.02), si = std::sin(0.02);
  for (std::size_t v = 0; v < n; ++v) {
    // Rodrigues' rotation of the vertex about `axis`.
    const glm::dvec3 p(m.x[v], m.y[v], m.z[v]);
    const glm::dvec3 q = p * c + glm::cross(axis, p) * si + axis * glm::dot(axis, p) * (1.0 - c);
    m.x.push_back(static_cast<float>(q.x));
    m.y.push_back(static_cast<float>(q.y));
    m.z.push_back(static_cast<float>(q.z));
  }
  for (std::size_t i = 0; i < t; ++i)
    m.indices.push_back(m.indices[i] + static_cast<std::uint32_t>(n));
  m.nx.clear();
  m.ny.clear();
  m.nz.clear();
  Add(s, std::move(m), glm::dmat4(1.0), 0.5f);
  return s;
}

api::Verification VerifyWith(const scene::Scene& s, int samples, ABufferOrder order, int budget) {
  RenderOptions o;
  o.method = Method::kABuffer;
  o.samples = samples;
  o.abuffer_order = order;
  o.abuffer_budget = budget;
  return api::Verify(s, o);
}

struct Case {
  const char* name;
  scene::Scene scene;
  std::vector<int> samples;
  int budget = 128;  ///< 8: some pixels overflow, and are checked in front of their merge
};

TEST(Api, CrossingTransparentSurfacesVerifyWithTheExactOrder) {
  const Case cases[] = {
      {"bunny", Bunny(320, 180), {16, 32}},
      {"soup", Soup(160, 100), {1, 4, 16, 64}},
      {"shells", Shells(96, 54), {4, 16, 64}},
      {"layers", Layers(96, 54, glm::normalize(glm::dvec3(0.3, 0.8, 0.5))), {4, 16}},
      {"poles", Layers(96, 54, glm::dvec3(0.0, 1.0, 0.0)), {4, 16}},
      {"soup, budget 8", Soup(160, 100), {16, 64}, 8}};
  for (const Case& c : cases) {
    std::int64_t pixel_order = 0;
    for (int samples : c.samples) {
      const std::string what = std::string(c.name) + " x" + std::to_string(samples);
      const api::Verification exact = VerifyWith(c.scene, samples, ABufferOrder::kExact, c.budget);
      EXPECT_EQ(exact.report.unexplained, 0) << what << ": edge " << exact.report.edge;
      EXPECT_EQ(exact.report.pixel_order, 0) << what;
      if (c.budget < 128) {
        EXPECT_GT(exact.abuffer->report.approximated_pixels, 0) << what;
      } else {
        EXPECT_EQ(exact.abuffer->report.approximated_pixels, 0) << what;
      }
      if (samples > 1) {
        EXPECT_GT(exact.raster.stats.counts.at("abuffer.crossing_pixels"), 0) << what;
      }
      const api::Verification zmin = VerifyWith(c.scene, samples, ABufferOrder::kZmin, c.budget);
      EXPECT_EQ(zmin.report.unexplained, 0) << what << " (zmin)";
      pixel_order += zmin.report.pixel_order;
    }
    EXPECT_GT(pixel_order, 0) << c.name;
  }
}

}  // namespace
}  // namespace tessera
