// Barycentrics on demand: the z-buffer stores none, and shading derives them
// from the ids and each sample's view ray (scene::RayBarycentrics). Held
// against Embree, which reports its own hit barycentrics: Gouraud and Phong
// images of the two agree on every sample where both see the same triangle.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "api/api.h"

namespace tessera {
namespace {

TEST(Barycentrics, DefinitionIsExactAtVerticesCentroidAndEdgeOn) {
  const std::array<glm::dvec3, 3> q = {glm::dvec3(-1, -1, -3), glm::dvec3(2, -1, -4),
                                       glm::dvec3(0, 1.5, -2)};
  const scene::RayBarycentrics b(q);
  for (int k = 0; k < 3; ++k) {
    const glm::dvec3 at = b.At(q[k]);  // the ray through vertex k
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(at[j], j == k ? 1.0 : 0.0, 1e-15) << k << j;
  }
  const glm::dvec3 centre = b.At((q[0] + q[1] + q[2]) / 3.0);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(centre[j], 1.0 / 3.0, 1e-15);
  // Scaling the ray changes nothing (any point along it).
  const glm::dvec3 far = b.At(7.5 * (q[0] + 2.0 * q[1] + q[2]) / 4.0);
  EXPECT_NEAR(far[0], 0.25, 1e-15);
  EXPECT_NEAR(far[1], 0.5, 1e-15);
  // A ray in the plane of a triangle through the eye: no hit point, the
  // documented (1/3, 1/3, 1/3).
  const scene::RayBarycentrics edge_on(
      {glm::dvec3(1, 0, -1), glm::dvec3(-1, 0, -2), glm::dvec3(0, 0, -3)});
  EXPECT_EQ(edge_on.At(glm::dvec3(0.1, 0.0, -1.0)), glm::dvec3(1.0 / 3.0));
}

TEST(Barycentrics, ShadingOnDemandAgreesWithEmbreesHits) {
  scene::Scene s;
  s.width = 96;
  s.height = 64;
  s.camera.eye = glm::dvec3(0.3, 0.8, 2.6);
  s.meshes.push_back(scene::Generate({"sphere", 3000, 1}));
  s.instances.push_back({0, glm::dmat4(1.0), {}});
  RenderOptions options;
  options.threads = 2;
  const api::Frame raster = api::Renderer(options).Render(s);
  const api::Frame truth = api::Truth(s, options, false);
  ASSERT_FALSE(raster.visibility.has_barycentrics());
  ASSERT_TRUE(truth.visibility.has_barycentrics());
  for (shade::Shading mode : {shade::Shading::kGouraud, shade::Shading::kPhong}) {
    const Image a = shade::Shade(raster.visibility, s, {mode, {}, 2});
    const Image b = shade::Shade(truth.visibility, s, {mode, {}, 2});
    int compared = 0;
    double worst = 0.0;
    for (std::size_t p = 0; p < a.pixels.size(); ++p) {
      if (raster.visibility.mesh_id[p] == kNoHit ||
          raster.visibility.prim_id[p] != truth.visibility.prim_id[p]) {
        continue;
      }
      ++compared;
      for (int c = 0; c < 3; ++c) {
        worst = std::max(worst, static_cast<double>(std::fabs(a.pixels[p][c] - b.pixels[p][c])));
      }
    }
    EXPECT_GT(compared, 1500);
    // Embree's u, v are floats from float vertices: a few 2^-24 relative,
    // amplified by the triangle's conditioning; a colour moves by at most
    // 3 · |Δb| · its largest vertex colour (<= 1). 1e-4 is far below the
    // change of a barycentric across one pixel of these triangles (~0.1).
    EXPECT_LT(worst, 1e-4) << shade::ToString(mode);
  }
}

}  // namespace
}  // namespace tessera
