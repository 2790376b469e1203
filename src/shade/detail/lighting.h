// The shading models of shade/, one colour each: false colour per mesh id and
// the local illumination model of the lecture (ambient I = ka·Ia, plus
// Lambert diffuse and Phong's specular term per light), evaluated in double
// by flat, Gouraud and Phong shading alike. Internal to shade/.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "scene/scene.h"

namespace tessera::shade::detail {

/// Ia of the ambient model: the only light is ambient, of unit strength, so
/// I = ka·C (the lecture's I = ka·Ia).
inline constexpr double kAmbientIa = 1.0;

/// A distinct, stable colour per mesh id (linear RGB).
glm::dvec3 FalseColor(std::uint32_t mesh_id);

/// A light in world space. `vector` is the unit direction towards the light
/// (directional) or the light's position (point); radiance = color·intensity.
struct WorldLight {
  bool point = false;
  glm::dvec3 vector{0.0};
  glm::dvec3 radiance{0.0};
};

/// Everything the local model needs besides the surface: eye, Ia and lights.
struct LightRig {
  glm::dvec3 eye{0.0};
  glm::dvec3 ambient{0.0};
  std::vector<WorldLight> lights;
};

/// The scene's lights in world space; camera-space lights go through the
/// camera frame (view x = right, y = up, z = -forward). Throws Error when a
/// camera-space light needs a camera without orientation.
LightRig MakeLightRig(const scene::Scene& scene);

/// A material's coefficients in double.
struct Reflectance {
  glm::dvec3 color{0.0};
  double ka = 0.0, kd = 0.0, ks = 0.0, shininess = 0.0;
};
Reflectance ToReflectance(const scene::Material& material);

/// v / |v|, or (0,0,0) when v has no finite non-zero length.
glm::dvec3 Unit(const glm::dvec3& v);

/// The local model at world point p with unit normal n (or 0 for none):
///   I = C·(ka·Ia + kd·Σ Il·max(0, N·L)) + ks·Σ_{N·L>0} Il·max(0, R·V)^n,
/// R = 2(N·L)N − L the mirror direction of L, V the unit direction to the eye
/// (Phong 1975; the lecture's Phong shading). Point lights are unattenuated.
glm::dvec3 Illuminate(const LightRig& rig, const Reflectance& m, const glm::dvec3& p,
                      const glm::dvec3& n);

}  // namespace tessera::shade::detail
