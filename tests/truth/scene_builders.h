// Scenes made in code for the truth and compare tests, plus an independent
// statement of the camera conventions (right-handed look-at down -z, screen
// y down) used as the oracle that places geometry at known screen positions.
#pragma once

#include <cmath>
#include <cstdint>
#include <glm/glm.hpp>
#include <numbers>
#include <utility>
#include <vector>

#include "scene/scene.h"

namespace tessera::test {

/// The camera's orthonormal frame, derived here rather than from ViewMatrix.
struct CameraBasis {
  glm::dvec3 eye, forward, right, up;
  double tan_x = 0.0, tan_y = 0.0;
};

inline CameraBasis Basis(const scene::Scene& scene) {
  const scene::Camera& c = scene.camera;
  CameraBasis b;
  b.eye = c.eye;
  b.forward = glm::normalize(c.target - c.eye);
  b.right = glm::normalize(glm::cross(b.forward, c.up));
  b.up = glm::cross(b.right, b.forward);
  b.tan_y = std::tan(c.fov_y_deg * std::numbers::pi / 360.0);
  b.tan_x = b.tan_y * scene.width / scene.height;
  return b;
}

/// The world point seen at screen position `s` (pixels) at view depth `w`.
inline glm::dvec3 ScreenToWorld(const scene::Scene& scene, glm::dvec2 s, double w) {
  const CameraBasis b = Basis(scene);
  const double ndc_x = 2.0 * s.x / scene.width - 1.0;
  const double ndc_y = 1.0 - 2.0 * s.y / scene.height;
  return b.eye + b.right * (ndc_x * b.tan_x * w) + b.up * (ndc_y * b.tan_y * w) + b.forward * w;
}

/// View depth w of a world point.
inline double ViewDepth(const scene::Scene& scene, const glm::dvec3& p) {
  const CameraBasis b = Basis(scene);
  return glm::dot(p - b.eye, b.forward);
}

inline scene::Mesh MakeMesh(const std::vector<glm::dvec3>& vertices,
                            std::vector<std::uint32_t> indices) {
  scene::Mesh mesh;
  for (const glm::dvec3& v : vertices) {
    mesh.x.push_back(static_cast<float>(v.x));
    mesh.y.push_back(static_cast<float>(v.y));
    mesh.z.push_back(static_cast<float>(v.z));
  }
  mesh.indices = std::move(indices);
  return mesh;
}

/// A UV sphere centred at the origin whose every triangle is wound so that
/// (v1 - v0) × (v2 - v0) points outwards. Closed and watertight: poles are
/// single vertices and the seam reuses the first column.
inline scene::Mesh UvSphere(int rings, int segments, double radius) {
  std::vector<glm::dvec3> v;
  v.push_back({0.0, radius, 0.0});
  for (int i = 1; i < rings; ++i) {
    const double theta = std::numbers::pi * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double phi = 2.0 * std::numbers::pi * j / segments;
      v.push_back(radius * glm::dvec3(std::sin(theta) * std::cos(phi), std::cos(theta),
                                      std::sin(theta) * std::sin(phi)));
    }
  }
  v.push_back({0.0, -radius, 0.0});
  const auto at = [&](int ring, int seg) -> std::uint32_t {
    if (ring == 0) return 0;
    if (ring == rings) return static_cast<std::uint32_t>(v.size() - 1);
    return static_cast<std::uint32_t>(1 + (ring - 1) * segments + (seg % segments));
  };
  std::vector<std::uint32_t> idx;
  const auto add = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    if (a == b || b == c || a == c) return;
    const glm::dvec3 n = glm::cross(v[b] - v[a], v[c] - v[a]);
    if (glm::dot(n, v[a] + v[b] + v[c]) < 0.0) std::swap(b, c);
    idx.insert(idx.end(), {a, b, c});
  };
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      add(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      add(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  }
  return MakeMesh(v, std::move(idx));
}

/// An empty scene of the given size looking from `eye` at `target`.
inline scene::Scene MakeScene(int width, int height, glm::dvec3 eye, glm::dvec3 target) {
  scene::Scene scene;
  scene.width = width;
  scene.height = height;
  scene.camera.eye = eye;
  scene.camera.target = target;
  return scene;
}

/// Appends `mesh` and one instance of it; returns the instance (mesh id).
inline std::uint32_t AddInstance(scene::Scene& scene, scene::Mesh mesh,
                                 const glm::dmat4& model = glm::dmat4(1.0)) {
  scene.meshes.push_back(std::move(mesh));
  scene::Instance instance;
  instance.mesh = static_cast<std::uint32_t>(scene.meshes.size() - 1);
  instance.model = model;
  scene.instances.push_back(instance);
  return static_cast<std::uint32_t>(scene.instances.size() - 1);
}

}  // namespace tessera::test
