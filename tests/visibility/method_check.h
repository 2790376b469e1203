// Shared by the object-space method tests: random and hand-built scenes, and
// the check of a method's VisibilityBuffer against the scalar z-buffer
// (api::Renderer with the reference engine), classified sample by sample
// with compare/'s classes (the z-buffer plays the role of the reference).
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "api/api.h"
#include "compare/compare.h"
#include "truth/scene_builders.h"

namespace tessera::test {

struct MethodCheck {
  api::Frame method;
  api::Frame zbuffer;
  compare::Report report;
  std::int64_t identical = 0;  ///< samples equal in every channel, bit for bit
};

inline MethodCheck CheckAgainstZBuffer(const scene::Scene& scene, const RenderOptions& options) {
  RenderOptions z = options;
  z.method = Method::kZBuffer;
  z.engine = Engine::kReference;
  // The object-space methods follow the frame's contract (ContractOf), so
  // the z-buffer they must equal is the one of the same contract.
  z.precision = ContractOf(options);
  MethodCheck check;
  check.zbuffer = api::Renderer(z).Render(scene);
  check.method = api::Renderer(options).Render(scene);
  check.report = compare::CompareBuffers(check.method.visibility, check.zbuffer.visibility, scene,
                                         options);
  const VisibilityBuffer& a = check.method.visibility;
  const VisibilityBuffer& b = check.zbuffer.visibility;
  for (std::size_t i = 0; i < a.num_samples(); ++i) {
    // The z-buffer stores no barycentrics (shading derives them), so the
    // stored ones of the method are not compared.
    check.identical +=
        (a.depth[i] == b.depth[i] && a.mesh_id[i] == b.mesh_id[i] && a.prim_id[i] == b.prim_id[i])
            ? 1
            : 0;
  }
  return check;
}

inline std::string Describe(const compare::Report& r) {
  return "samples " + std::to_string(r.samples) + ", agree " + std::to_string(r.agree) +
         ", edge " + std::to_string(r.edge) + ", depth_tie " + std::to_string(r.depth_tie) +
         ", unexplained " + std::to_string(r.unexplained);
}

/// A camera at the origin looking down -z.
inline scene::Scene OriginScene(int width, int height) {
  return MakeScene(width, height, {0.0, 0.0, 0.0}, {0.0, 0.0, -1.0});
}

/// Adds one instance holding the given triangles (three points each).
inline std::uint32_t AddTriangles(scene::Scene& scene, const std::vector<glm::dvec3>& points) {
  std::vector<std::uint32_t> idx(points.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<std::uint32_t>(i);
  return AddInstance(scene, MakeMesh(points, idx));
}

/// `count` random triangles with corners in a box in front of an
/// origin camera, large enough that many overlap and interpenetrate.
inline scene::Scene RandomTriangles(std::uint64_t seed, int count, double size, int width = 96) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Scene scene = OriginScene(width, width * 3 / 4);
  std::vector<glm::dvec3> points;
  for (int t = 0; t < count; ++t) {
    const glm::dvec3 c(0.8 * u(rng), 0.6 * u(rng), -3.0 + u(rng));
    for (int k = 0; k < 3; ++k) {
      points.push_back(c + size * glm::dvec3(u(rng), u(rng), u(rng)));
    }
  }
  AddTriangles(scene, points);
  return scene;
}

/// Expects zero unexplained samples; on failure prints the classes and the
/// first unexplained samples (what each buffer saw there).
inline void ExpectExplained(const MethodCheck& check, const std::string& what) {
  std::string detail;
  const VisibilityBuffer& a = check.method.visibility;
  const VisibilityBuffer& b = check.zbuffer.visibility;
  int shown = 0;
  for (std::size_t i = 0; i < check.report.classes.size() && shown < 5; ++i) {
    if (check.report.classes[i] != compare::SampleClass::kUnexplained) continue;
    ++shown;
    const std::size_t pixel = i / a.pattern.offsets.size();
    detail += "\n  pixel (" + std::to_string(pixel % a.width) + ", " +
              std::to_string(pixel / a.width) + ") sample " +
              std::to_string(i % a.pattern.offsets.size()) + ": method mesh " +
              std::to_string(a.mesh_id[i]) + " prim " + std::to_string(a.prim_id[i]) +
              " depth " + std::to_string(a.depth[i]) + ", z-buffer mesh " +
              std::to_string(b.mesh_id[i]) + " prim " + std::to_string(b.prim_id[i]) +
              " depth " + std::to_string(b.depth[i]);
  }
  EXPECT_EQ(check.report.unexplained, 0) << what << ": " << Describe(check.report) << detail;
}

/// One method's sweep over random overlapping and interpenetrating
/// triangles (RandomTriangles of seeds 1..12, 0.5 in size): the options for
/// each seed and what every check must satisfy. Each method's test file
/// instantiates RandomScenes with its case; the one TEST_P is in
/// random_scenes_test.cpp.
struct RandomSceneCase {
  std::string name;
  int triangles = 24;
  std::function<RenderOptions(std::uint64_t seed)> options;
  std::function<void(const MethodCheck& check, const std::string& what)> expect;
};

class RandomScenes : public ::testing::TestWithParam<RandomSceneCase> {};

inline std::string RandomSceneName(const ::testing::TestParamInfo<RandomSceneCase>& info) {
  return info.param.name;
}

inline void RunRandomScenes(const RandomSceneCase& c) {
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const scene::Scene scene = RandomTriangles(seed, c.triangles, 0.5);
    c.expect(CheckAgainstZBuffer(scene, c.options(seed)), "seed " + std::to_string(seed));
  }
}

}  // namespace tessera::test
