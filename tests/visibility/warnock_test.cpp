// Warnock's area subdivision against the scalar z-buffer: every decision is
// exact or conservative, so the buffers must be identical bit for bit (a
// stronger claim than "explained"), on random interpenetrating triangles,
// meshes from several eyes, every depth format and multisampling; and the
// subdivision's own counters must add up.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "visibility/method_check.h"

namespace tessera {
namespace {

using test::CheckAgainstZBuffer;
using test::RandomScenes;

RenderOptions Warnock() {
  RenderOptions o;
  o.method = Method::kWarnock;
  return o;
}

void ExpectIdentical(const test::MethodCheck& check, const std::string& what) {
  test::ExpectExplained(check, what);
  EXPECT_EQ(check.identical, static_cast<std::int64_t>(check.zbuffer.visibility.num_samples()))
      << what << ": " << test::Describe(check.report);
}

test::RandomSceneCase RandomCase() {
  test::RandomSceneCase c;
  c.name = "Warnock";
  c.triangles = 40;
  c.options = [](std::uint64_t seed) {
    const DepthFormat formats[] = {DepthFormat::kF32Reversed, DepthFormat::kF32,
                                   DepthFormat::kU24, DepthFormat::kU16};
    RenderOptions o = Warnock();
    o.samples = seed % 3 == 0 ? 4 : 1;
    o.depth = formats[seed % 4];
    return o;
  };
  c.expect = ExpectIdentical;
  return c;
}

INSTANTIATE_TEST_SUITE_P(Warnock, RandomScenes, ::testing::Values(RandomCase()),
                         test::RandomSceneName);

TEST(Warnock, MeshesFromSeveralEyesEqualTheZBuffer) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int view = 0; view < 6; ++view) {
    const glm::dvec3 eye = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng))) * 3.0;
    scene::Scene scene = test::MakeScene(96, 64, eye, {0.0, 0.0, 0.0});
    test::AddInstance(scene, test::UvSphere(10, 16, 0.8));
    glm::dmat4 shifted(1.0);
    shifted[3] = glm::dvec4(0.4, 0.1, -0.3, 1.0);
    test::AddInstance(scene, test::UvSphere(8, 12, 0.7), shifted);
    const test::MethodCheck check = CheckAgainstZBuffer(scene, Warnock());
    ExpectIdentical(check, "view " + std::to_string(view));
  }
}

TEST(Warnock, CountersDescribeTheSubdivision) {
  // A large quad in front of a smaller one: most regions are resolved
  // without reaching pixels (surrounded by the front quad, or empty).
  scene::Scene scene = test::OriginScene(128, 96);
  test::AddTriangles(scene, {{-0.3, -0.3, -2.0},
                             {0.3, -0.3, -2.0},
                             {0.3, 0.3, -2.0},
                             {-0.3, -0.3, -2.0},
                             {0.3, 0.3, -2.0},
                             {-0.3, 0.3, -2.0},
                             {-0.8, -0.8, -3.0},
                             {0.8, -0.8, -3.0},
                             {0.8, 0.8, -3.0},
                             {-0.8, -0.8, -3.0},
                             {0.8, 0.8, -3.0},
                             {-0.8, 0.8, -3.0}});
  const test::MethodCheck check = CheckAgainstZBuffer(scene, Warnock());
  ExpectIdentical(check, "two quads");
  const auto& c = check.method.stats.counts;
  // Every region is resolved one way or subdivided into up to four: the
  // resolved ones are leaves of the quadtree.
  const std::int64_t resolved = c.at("warnock.empty") + c.at("warnock.single") +
                                c.at("warnock.surrounded") + c.at("warnock.leaves");
  EXPECT_LE(resolved, c.at("warnock.regions"));
  EXPECT_GT(c.at("warnock.surrounded"), 0);
  EXPECT_GT(c.at("warnock.empty"), 0);
  // Far fewer regions than pixels: the point of the method.
  EXPECT_LT(c.at("warnock.regions"), 128 * 96 / 4);
  // Each sample is written at most as often as the z-buffer's overdraw.
  EXPECT_LE(c.at("samples.written"), check.zbuffer.stats.counts.at("samples.written"));
}

TEST(Warnock, DegenerateInputIsHandled) {
  scene::Scene scene = test::OriginScene(48, 36);
  test::AddTriangles(scene, {{-0.5, 0.0, -3.0},
                             {0.0, 0.0, -3.0},
                             {0.5, 0.0, -3.0},
                             {0.2, 0.2, -2.0},
                             {0.2, 0.2, -2.0},
                             {0.4, 0.5, -2.5},
                             {-0.8, -0.6, -3.0},
                             {0.6, -0.6, -3.0},
                             {-0.1, 0.6, -3.0},
                             {-0.8, -0.6, -3.0},
                             {0.6, -0.6, -3.0},
                             {-0.1, 0.6, -3.0},
                             {0.0, -0.5, -2.0},
                             {0.0, 0.5, -2.0},
                             {0.0, 0.0, -4.0}});
  ExpectIdentical(CheckAgainstZBuffer(scene, Warnock()), "degenerate");
}

}  // namespace
}  // namespace tessera
