// Test-side helpers of the culling tests: random scenes of coherent meshes
// (spheres, terrain patches, cubes) under random placements and cameras,
// frames rendered by either engine, and a bit-for-bit visibility comparison.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include "core/core.h"
#include "raster/raster.h"
#include "scene/scene.h"

namespace tessera::raster::testing {

/// Counts the samples whose depth bits or ids differ;
/// -1 when the buffers differ in size.
inline std::int64_t CountDifferences(const VisibilityBuffer& a, const VisibilityBuffer& b) {
  if (a.width != b.width || a.height != b.height || a.num_samples() != b.num_samples()) {
    return -1;
  }
  const auto bits = [](float f) { return std::bit_cast<std::uint32_t>(f); };
  std::int64_t n = 0;
  for (std::size_t i = 0; i < a.num_samples(); ++i) {
    const bool same = bits(a.depth[i]) == bits(b.depth[i]) && a.mesh_id[i] == b.mesh_id[i] &&
                      a.prim_id[i] == b.prim_id[i];
    n += same ? 0 : 1;
  }
  return n;
}

/// One frame of either engine with the options' standard sample pattern.
struct RasterFrame {
  VisibilityBuffer visibility;
  Stats stats;
};

inline RasterFrame RenderFrame(const scene::Scene& s, const RenderOptions& options) {
  RasterFrame f;
  const SamplePattern pattern = *SamplePattern::Standard(options.samples);
  if (options.engine == Engine::kReference) {
    RasterizeReference(s, options, pattern, f.visibility, f.stats);
  } else {
    RasterizeTiled(s, options, pattern, f.visibility, f.stats);
  }
  return f;
}

/// A random rigid motion, a scale per axis in [0.3, 2] and, with probability
/// 1/4, a mirror (negative determinant: winding flips on screen).
inline glm::dmat4 RandomModel(std::mt19937_64& rng, double spread) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> scale(0.3, 2.0);
  glm::dmat4 m = glm::translate(glm::dmat4(1.0), spread * glm::dvec3(u(rng), u(rng), u(rng)));
  const glm::dvec3 axis = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)) + 1e-3);
  m = glm::rotate(m, M_PI * u(rng), axis);
  glm::dvec3 s(scale(rng), scale(rng), scale(rng));
  if (rng() % 4 == 0) s.x = -s.x;
  return glm::scale(m, s);
}

/// A scene of `instances` generated meshes (UV spheres, terrain patches and
/// cubes of a few thousand triangles: consecutive triangles are neighbours,
/// as in real meshes) around the origin, seen by a random camera that often
/// sees only part of them, sometimes from inside or across the near plane.
inline scene::Scene RandomClusterScene(std::uint64_t seed, int width, int height,
                                       int instances = 6) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  scene::Scene s;
  s.width = width;
  s.height = height;
  const double distance = 1.5 + 3.0 * std::abs(u(rng));
  s.camera.eye = distance * glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)) + 1e-3);
  s.camera.target = glm::dvec3(u(rng), u(rng), u(rng));
  s.camera.fov_y_deg = 30.0 + 40.0 * std::abs(u(rng));
  s.camera.near = 0.05 + 0.2 * std::abs(u(rng));
  s.camera.far = 6.0 + 20.0 * std::abs(u(rng));
  const char* kinds[] = {"sphere", "terrain", "cube", "sphere"};
  for (int i = 0; i < instances; ++i) {
    scene::GenerateSpec spec;
    spec.kind = kinds[rng() % 4];
    spec.triangles = spec.kind == "cube" ? 0 : 1000 + static_cast<std::int64_t>(rng() % 6000);
    spec.seed = seed + i;
    s.meshes.push_back(scene::Generate(spec));
    scene::Instance instance;
    instance.mesh = static_cast<std::uint32_t>(i);
    instance.model = RandomModel(rng, 2.0);
    s.instances.push_back(instance);
  }
  return s;
}

}  // namespace tessera::raster::testing
