// BSP tree against the scalar z-buffer, sample by sample (random overlapping
// and interpenetrating triangles, meshes from several eye points, degenerate
// input), and the tree's traversal order checked directly against ray casts
// from arbitrary eye points.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "visibility/detail/bsp_tree.h"
#include "visibility/method_check.h"

namespace tessera {
namespace {

using test::CheckAgainstZBuffer;
using test::ExpectExplained;
using test::RandomScenes;

RenderOptions Bsp() {
  RenderOptions o;
  o.method = Method::kBsp;
  return o;
}

test::RandomSceneCase RandomCase() {
  test::RandomSceneCase c;
  c.name = "Bsp";
  c.options = [](std::uint64_t seed) {
    RenderOptions o = Bsp();
    o.samples = seed % 2 ? 1 : 4;
    o.depth = seed % 3 == 0 ? DepthFormat::kU16 : DepthFormat::kF32Reversed;
    return o;
  };
  c.expect = [](const test::MethodCheck& check, const std::string& what) {
    ExpectExplained(check, what);
    EXPECT_GT(check.report.agree, check.report.samples * 9 / 10) << test::Describe(check.report);
    EXPECT_GE(check.method.stats.counts.at("bsp.nodes"), 1);
  };
  return c;
}

INSTANTIATE_TEST_SUITE_P(Bsp, RandomScenes, ::testing::Values(RandomCase()),
                         test::RandomSceneName);

TEST(Bsp, MeshesFromSeveralEyesAreExplained) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int view = 0; view < 6; ++view) {
    const glm::dvec3 eye = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng))) * 3.0;
    scene::Scene scene = test::MakeScene(80, 60, eye, {0.0, 0.0, 0.0});
    test::AddInstance(scene, test::UvSphere(8, 12, 0.8));
    glm::dmat4 shifted(1.0);
    shifted[3] = glm::dvec4(0.5, 0.2, -0.3, 1.0);
    test::AddInstance(scene, test::UvSphere(6, 10, 0.6), shifted);
    const test::MethodCheck check = CheckAgainstZBuffer(scene, Bsp());
    ExpectExplained(check, "view " + std::to_string(view));
  }
}

TEST(Bsp, DegenerateInputIsHandled) {
  scene::Scene scene = test::OriginScene(48, 36);
  test::AddTriangles(scene, {
                                {-0.5, 0.0, -3.0}, {0.0, 0.0, -3.0}, {0.5, 0.0, -3.0},
                                {0.2, 0.2, -2.0}, {0.2, 0.2, -2.0}, {0.4, 0.5, -2.5},
                                {-0.8, -0.6, -3.0}, {0.6, -0.6, -3.0}, {-0.1, 0.6, -3.0},
                                {-0.6, -0.5, -3.0}, {0.8, -0.4, -3.0}, {0.1, 0.7, -3.0},
                                {0.0, -0.5, -2.0}, {0.0, 0.5, -2.0}, {0.0, 0.0, -4.0},
                                {-0.8, -0.6, -3.0}, {0.6, -0.6, -3.0}, {0.0, -0.9, -2.5},
                            });
  const test::MethodCheck check = CheckAgainstZBuffer(scene, Bsp());
  ExpectExplained(check, "degenerate");
}

// Möller-Trumbore distance along a ray to a triangle, or -1.
double RayTriangle(const glm::dvec3& o, const glm::dvec3& d, const std::array<glm::dvec3, 3>& t) {
  const glm::dvec3 e1 = t[1] - t[0], e2 = t[2] - t[0];
  const glm::dvec3 p = glm::cross(d, e2);
  const double det = glm::dot(e1, p);
  if (std::abs(det) < 1e-14) return -1.0;
  const glm::dvec3 s = o - t[0];
  const double a = glm::dot(s, p) / det;
  const glm::dvec3 q = glm::cross(s, e1);
  const double b = glm::dot(d, q) / det;
  if (a < 0.0 || b < 0.0 || a + b > 1.0) return -1.0;
  return glm::dot(e2, q) / det;
}

bool OnSides(const std::vector<visibility::detail::Constraint>& constraints, std::int32_t c,
             const glm::dvec3& p) {
  for (; c >= 0; c = constraints[c].parent) {
    if ((constraints[c].plane.Side(p) >= 0.0) != constraints[c].positive) return false;
  }
  return true;
}

TEST(Bsp, TraversalIsBackToFrontFromAnyEye) {
  // Oracle: for random rays from random eyes, the pieces the ray meets must
  // be visited in order of decreasing distance (pieces are located by their
  // constraint planes at the hit point, independently of the tree's structure).
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::array<glm::dvec3, 3>> tris;
  for (int i = 0; i < 60; ++i) {
    const glm::dvec3 c(u(rng), u(rng), u(rng));
    tris.push_back({c + 0.6 * glm::dvec3(u(rng), u(rng), u(rng)),
                    c + 0.6 * glm::dvec3(u(rng), u(rng), u(rng)),
                    c + 0.6 * glm::dvec3(u(rng), u(rng), u(rng))});
  }
  visibility::detail::BspTree tree;
  tree.Build(tris, visibility::detail::BspTree::Options{});
  EXPECT_GT(tree.num_splits(), 0);  // random triangles interpenetrate
  int checked = 0;
  for (int e = 0; e < 20; ++e) {
    const glm::dvec3 eye = glm::dvec3(u(rng), u(rng), u(rng)) * 3.0;
    std::vector<visibility::detail::BspPiece> order;
    tree.Traverse(eye, [&](const visibility::detail::BspPiece& p) { order.push_back(p); });
    ASSERT_EQ(static_cast<std::int64_t>(order.size()), tree.num_pieces());
    for (int r = 0; r < 50; ++r) {
      const glm::dvec3 dir = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)) - eye / 3.0);
      double last = INFINITY;
      for (const visibility::detail::BspPiece& p : order) {
        const double t = RayTriangle(eye, dir, tris[p.source]);
        if (t <= 0.0 || !OnSides(tree.constraints(), p.constraint, eye + t * dir)) continue;
        EXPECT_LE(t, last * (1.0 + 1e-9)) << "eye " << e << " ray " << r;
        last = t;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 100);
}

}  // namespace
}  // namespace tessera
