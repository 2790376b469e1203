// The per-sample shading models: false colour by Fibonacci hashing of the
// mesh id, the camera-relative light and Bouknight's flat (per-face Lambert)
// intensity, all in double so every platform computes the same colours.
#include "shade/detail/lighting.h"

#include <cmath>

#include "core/core.h"

namespace tessera::shade::detail {

glm::dvec3 FalseColor(std::uint32_t mesh_id) {
  // Fibonacci hashing (Knuth, TAOCP vol. 3, §6.4): hue = frac(id / φ). Any two
  // consecutive ids land at least 0.38 of the hue circle apart, and later ids
  // keep splitting the largest gaps left (the three-distance theorem).
  const double kInversePhi = 0.6180339887498949;
  const double hue = std::fmod(mesh_id * kInversePhi, 1.0) * 6.0;
  // HSV → RGB at saturation 0.6, value 0.9: bright, yet never white.
  const double value = 0.9, chroma = 0.9 * 0.6;
  const double sector = std::floor(hue);
  const double x = chroma * (1.0 - std::fabs(std::fmod(hue, 2.0) - 1.0));
  const double m = value - chroma;
  switch (static_cast<int>(sector)) {
    case 0: return {value, x + m, m};
    case 1: return {x + m, value, m};
    case 2: return {m, value, x + m};
    case 3: return {m, x + m, value};
    case 4: return {x + m, m, value};
    default: return {value, m, x + m};
  }
}

glm::dvec3 CameraLightDirection(const scene::Camera& camera) {
  // The camera frame of a right-handed look-at: view x = right, y = up,
  // z = -forward. A view-space direction v is v.x·right + v.y·up − v.z·forward.
  const glm::dvec3 forward = glm::normalize(camera.target - camera.eye);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, camera.up));
  const glm::dvec3 up = glm::cross(right, forward);
  const glm::dvec3 view_light = glm::normalize(glm::dvec3(-0.4, 0.6, 1.0));
  const glm::dvec3 light =
      glm::normalize(view_light.x * right + view_light.y * up - view_light.z * forward);
  if (!std::isfinite(light.x) || !std::isfinite(light.y) || !std::isfinite(light.z)) {
    Fail("shade", "the camera has no orientation (eye equals target, or up is parallel to "
                  "the view direction)");
  }
  return light;
}

double FlatIntensity(const WorldTriangle& triangle, const glm::dvec3& eye,
                     const glm::dvec3& light) {
  const glm::dvec3 normal = glm::cross(triangle.p1 - triangle.p0, triangle.p2 - triangle.p0);
  const double length = glm::length(normal);
  if (!(length > 0.0) || !std::isfinite(length)) return kFlatAmbient;
  glm::dvec3 n = normal / length;
  // Two-sided lighting: the side facing the eye is the one lit. The plane
  // test uses a corner, so it agrees with backface culling for the face.
  if (glm::dot(n, eye - triangle.p0) < 0.0) n = -n;
  return kFlatAmbient + kFlatDiffuse * std::fmax(0.0, glm::dot(n, light));
}

}  // namespace tessera::shade::detail
