// Raster against truth on random scenes (fixed seeds): interpenetrating large
// triangles, spheres (one mirrored), a soup and a triangle crossing the near
// plane, at several sizes, every depth format, 4 and 8 sub-pixel bits, with
// and without backface culling. Every mismatch must be explained; the first
// unexplained samples are printed with the geometry that classified them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "compare/compare.h"
#include "compare/diagnostics.h"
#include "raster/raster.h"
#include "truth/scene_builders.h"
#include "truth/truth.h"

namespace tessera {
namespace {

using test::AddInstance;

glm::dmat4 Place(glm::dvec3 at, glm::dvec3 scale) {
  glm::dmat4 m(1.0);
  m[0][0] = scale.x;
  m[1][1] = scale.y;
  m[2][2] = scale.z;
  m[3] = glm::dvec4(at, 1.0);
  return m;
}

// A k×k grid of quads (two triangles each) spanning origin + [0,1]·u + [0,1]·v.
scene::Mesh Grid(glm::dvec3 origin, glm::dvec3 u, glm::dvec3 v, int k) {
  std::vector<glm::dvec3> p;
  std::vector<std::uint32_t> idx;
  for (int j = 0; j <= k; ++j) {
    for (int i = 0; i <= k; ++i) p.push_back(origin + (double(i) / k) * u + (double(j) / k) * v);
  }
  for (int j = 0; j < k; ++j) {
    for (int i = 0; i < k; ++i) {
      const std::uint32_t a = j * (k + 1) + i;
      idx.insert(idx.end(), {a, a + 1, a + k + 2, a, a + k + 2, a + k + 1});
    }
  }
  return test::MakeMesh(p, idx);
}

scene::Scene RandomScene(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto rand3 = [&] { return glm::dvec3(u(rng), u(rng), u(rng)); };
  const int widths[] = {160, 240, 320};
  const int width = widths[seed % 3];
  const glm::dvec3 eye = glm::normalize(rand3() + glm::dvec3(0.0, 0.0, 2.0)) * (3.0 + u(rng));
  scene::Scene scene = test::MakeScene(width, width * 9 / 16, eye, 0.2 * rand3());

  std::vector<glm::dvec3> v;
  std::vector<std::uint32_t> idx;
  for (std::uint32_t t = 0; t < 40; ++t) {
    const glm::dvec3 c = rand3();
    for (int k = 0; k < 3; ++k) v.push_back(c + 0.8 * rand3());
    idx.insert(idx.end(), {3 * t, 3 * t + 1, 3 * t + 2});
  }
  AddInstance(scene, test::MakeMesh(v, idx));
  const scene::Mesh sphere = scene::Generate({"sphere", 3000, seed});
  AddInstance(scene, sphere, Place(rand3(), glm::dvec3(0.5 + 0.3 * u(rng))));
  AddInstance(scene, sphere, Place(rand3(), glm::dvec3(-0.6, 0.5, 0.5)));  // mirrored
  AddInstance(scene, scene::Generate({"soup", 2000, seed}), Place(0.3 * rand3(), glm::dvec3(0.8)));

  // Coplanar surfaces with different ids (z-fighting): one grid twice, and a
  // differently tessellated grid over the same rectangle of the same plane.
  const glm::dvec3 origin = 0.5 * rand3(), du = glm::normalize(rand3()),
                   n = glm::normalize(rand3());
  const glm::dvec3 dv = glm::normalize(glm::cross(n, du));
  AddInstance(scene, Grid(origin, 1.6 * du, 1.6 * dv, 6));
  AddInstance(scene, Grid(origin, 1.6 * du, 1.6 * dv, 6));
  AddInstance(scene, Grid(origin, 1.6 * du, 1.6 * dv, 5));

  // A large triangle through the near plane, partly behind the eye.
  const test::CameraBasis b = test::Basis(scene);
  AddInstance(scene, test::MakeMesh({eye - 0.5 * b.forward + 3.0 * b.right - 0.2 * b.up,
                                     eye - 0.5 * b.forward - 3.0 * b.right - 0.3 * b.up,
                                     eye + 5.0 * b.forward + 0.4 * b.up + 0.1 * b.right},
                                    {0, 1, 2}));
  return scene;
}

struct Tally {
  std::int64_t mismatches = 0, edge = 0, ties = 0, unexplained = 0;
  double max_tie_spacings = 0.0;  // |d_a - d_b| / resolution over float-format ties
};

void CheckAgreement(const scene::Scene& scene, const RenderOptions& options,
                    const SamplePattern& pattern, Tally& tally) {
  const bool cull = (options.cull & kCullBackface) != 0;
  Stats stats;
  VisibilityBuffer raster, truth;
  raster::RasterizeReference(scene, options, pattern, raster, stats);
  truth::Tracer tracer(scene, options, stats);
  tracer.Trace(pattern, cull, truth, stats);
  const compare::Report report = compare::CompareBuffers(raster, truth, scene, options);
  tally.mismatches += report.samples - report.agree;
  tally.edge += report.edge;
  tally.ties += report.depth_tie;
  tally.unexplained += report.unexplained;
  test::ExplainUnexplained(scene, options, raster, truth, report, 4);
  const bool is_float =
      options.depth == DepthFormat::kF32 || options.depth == DepthFormat::kF32Reversed;
  if (is_float) {
    tally.max_tie_spacings =
        std::fmax(tally.max_tie_spacings, test::LargestTie(scene, options, raster, truth, report));
  }
  EXPECT_EQ(report.unexplained, 0)
      << ToString(options.depth) << ", " << options.subpixel_bits << " bits, cull " << cull;
}

TEST(Compare, RasterAgreesWithTruthOnRandomScenes) {
  const SamplePattern four{{{0.375, 0.125}, {0.875, 0.375}, {0.125, 0.625}, {0.625, 0.875}}};
  Tally tally;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const scene::Scene scene = RandomScene(seed);
    for (DepthFormat format :
         {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU24, DepthFormat::kU16}) {
      for (int bits : {4, 8}) {
        RenderOptions options;
        options.depth = format;
        options.subpixel_bits = bits;
        options.cull = seed % 2 == 0 ? (kCullFrustum | kCullBackface) : kCullFrustum;
        CheckAgreement(scene, options, seed % 3 == 0 ? four : SamplePattern::Center(), tally);
      }
    }
  }
  std::printf(
      "mismatches %lld: edge %lld, depth tie %lld, unexplained %lld; "
      "largest float tie %.2f spacings\n",
      static_cast<long long>(tally.mismatches), static_cast<long long>(tally.edge),
      static_cast<long long>(tally.ties), static_cast<long long>(tally.unexplained),
      tally.max_tie_spacings);
  EXPECT_GT(tally.edge, 0);
  EXPECT_EQ(tally.unexplained, 0);
}

}  // namespace
}  // namespace tessera
