// Hand-built scenes for the compare tests: a camera at the origin looking
// down -z and triangles placed exactly (in double) at chosen screen positions
// and view depths, through the model matrix of a unit triangle.
#pragma once

#include <array>
#include <cstdint>
#include <glm/glm.hpp>

#include "core/core.h"
#include "truth/scene_builders.h"

namespace tessera::test {

inline scene::Scene CompareScene(int width = 64, int height = 36) {
  return MakeScene(width, height, {0.0, 0.0, 0.0}, {0.0, 0.0, -1.0});
}

/// Adds an instance whose single triangle has world vertices a, b, c exactly:
/// the mesh is the unit triangle (0,0,0), (1,0,0), (0,1,0) (exact in float)
/// and the model matrix maps it onto a, b, c in double.
inline std::uint32_t AddExactTriangle(scene::Scene& scene, glm::dvec3 a, glm::dvec3 b,
                                      glm::dvec3 c) {
  glm::dmat4 model(1.0);
  model[0] = glm::dvec4(b - a, 0.0);
  model[1] = glm::dvec4(c - a, 0.0);
  model[2] = glm::dvec4(glm::cross(b - a, c - a), 0.0);
  model[3] = glm::dvec4(a, 1.0);
  return AddInstance(scene, MakeMesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {0, 1, 2}), model);
}

/// A triangle facing the camera at view depth w with the given screen corners.
inline std::uint32_t AddScreenTriangle(scene::Scene& scene, glm::dvec2 a, glm::dvec2 b,
                                       glm::dvec2 c, double w) {
  return AddExactTriangle(scene, ScreenToWorld(scene, a, w), ScreenToWorld(scene, b, w),
                          ScreenToWorld(scene, c, w));
}

/// A quad facing the camera at depth w, corners p0 (bottom-left), p1, p2, p3
/// counter-clockwise, split along p0-p2 into prims 0 (p0 p1 p2) and 1 (p0 p2 p3).
/// p2 must equal p1 + p3 - p0 (a parallelogram).
inline std::uint32_t AddScreenQuad(scene::Scene& scene, glm::dvec2 p0, glm::dvec2 p1, glm::dvec2 p3,
                                   double w) {
  const glm::dvec3 a = ScreenToWorld(scene, p0, w);
  const glm::dvec3 b = ScreenToWorld(scene, p1, w);
  const glm::dvec3 d = ScreenToWorld(scene, p3, w);
  glm::dmat4 model(1.0);
  model[0] = glm::dvec4(b - a, 0.0);
  model[1] = glm::dvec4(d - a, 0.0);
  model[2] = glm::dvec4(glm::cross(b - a, d - a), 0.0);
  model[3] = glm::dvec4(a, 1.0);
  return AddInstance(
      scene, MakeMesh({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {0, 1, 2, 0, 2, 3}), model);
}

/// An empty buffer of the scene's size with one centre sample per pixel.
inline VisibilityBuffer EmptyBuffer(const scene::Scene& scene, DepthFormat format,
                                    const SamplePattern& pattern = SamplePattern::Center()) {
  VisibilityBuffer b;
  b.Reset(scene.width, scene.height, pattern, format);
  return b;
}

inline void SetHit(VisibilityBuffer& b, std::size_t i, std::uint32_t mesh, std::uint32_t prim,
                   float depth = 0.5f) {
  b.mesh_id[i] = mesh;
  b.prim_id[i] = prim;
  b.depth[i] = depth;
}

/// The view depth whose window depth in `format` is d (inverse of WindowDepth).
inline double ViewDepthOf(DepthFormat format, const scene::Camera& c, double d) {
  const double n = c.near, f = c.far;
  if (format == DepthFormat::kF32Reversed) return n * f / (d * (f - n) + n);
  return f * n / (f - d * (f - n));
}

}  // namespace tessera::test
