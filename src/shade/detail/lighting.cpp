// The per-sample shading models: false colour by Fibonacci hashing of the
// mesh id, lights brought to world space, and the local illumination model,
// all in double so every platform computes the same colours.
#include "shade/detail/lighting.h"

#include <cmath>

#include "core/core.h"

namespace tessera::shade::detail {
namespace {

/// The camera frame of a right-handed look-at: right, up, forward.
struct CameraFrame {
  glm::dvec3 right, up, forward;
};

CameraFrame Frame(const scene::Camera& camera) {
  const glm::dvec3 forward = glm::normalize(camera.target - camera.eye);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, camera.up));
  const glm::dvec3 up = glm::cross(right, forward);
  for (const glm::dvec3& v : {forward, right, up}) {
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) {
      Fail("shade", "a camera-space light needs a camera with an orientation (eye equals "
                    "target, or up is parallel to the view direction)");
    }
  }
  return {right, up, forward};
}

/// A view-space vector v in world space: v.x·right + v.y·up − v.z·forward.
glm::dvec3 ToWorld(const CameraFrame& f, const glm::dvec3& v) {
  return v.x * f.right + v.y * f.up - v.z * f.forward;
}

}  // namespace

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

LightRig MakeLightRig(const scene::Scene& scene) {
  LightRig rig;
  rig.eye = scene.camera.eye;
  rig.ambient = scene.ambient;
  for (const scene::Light& light : scene.lights) {
    const bool camera = light.space == scene::Light::Space::kCamera;
    WorldLight w;
    w.point = light.kind == scene::Light::Kind::kPoint;
    w.radiance = light.color * light.intensity;
    if (w.point) {
      w.vector = camera ? scene.camera.eye + ToWorld(Frame(scene.camera), light.position)
                        : light.position;
    } else {
      // Towards the light: the opposite of the way it travels.
      const glm::dvec3 towards = glm::normalize(-light.direction);
      w.vector = glm::normalize(camera ? ToWorld(Frame(scene.camera), towards) : towards);
    }
    rig.lights.push_back(w);
  }
  return rig;
}

Reflectance ToReflectance(const scene::Material& material) {
  return {glm::dvec3(material.color), material.ka, material.kd, material.ks,
          material.shininess};
}

glm::dvec3 Unit(const glm::dvec3& v) {
  const double length = glm::length(v);
  if (!(length > 0.0) || !std::isfinite(length)) return glm::dvec3(0.0);
  return v / length;
}

glm::dvec3 Illuminate(const LightRig& rig, const Reflectance& m, const glm::dvec3& p,
                      const glm::dvec3& n) {
  glm::dvec3 diffuse(0.0), specular(0.0);
  // The direction to the eye only enters the specular term: without one
  // (ks = 0, the default) its square root and divisions are skipped.
  const glm::dvec3 v = m.ks == 0.0 ? glm::dvec3(0.0) : Unit(rig.eye - p);
  for (const WorldLight& light : rig.lights) {
    const glm::dvec3 l = light.point ? Unit(light.vector - p) : light.vector;
    const double n_dot_l = glm::dot(n, l);
    if (!(n_dot_l > 0.0)) continue;  // the light is behind the surface (or n is 0)
    diffuse += light.radiance * n_dot_l;
    if (m.ks == 0.0) continue;
    const glm::dvec3 r = 2.0 * n_dot_l * n - l;
    specular += light.radiance * std::pow(std::fmax(0.0, glm::dot(r, v)), m.shininess);
  }
  return m.color * (m.ka * rig.ambient + m.kd * diffuse) + m.ks * specular;
}

}  // namespace tessera::shade::detail
