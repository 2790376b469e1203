// The shading models of shade/, one sample's colour each: false colour per
// mesh id, ambient (I = ka·Ia) and flat (Bouknight 1970: one Lambert term per
// face under a light at infinity). Internal to shade/.
#pragma once

#include <cstdint>

#include <glm/glm.hpp>

#include "scene/scene.h"

namespace tessera::shade::detail {

/// Flat shading's ambient term and the diffuse weight that fills the rest, so
/// that a face turned fully to the light gets exactly its material colour.
inline constexpr double kFlatAmbient = 0.15;
inline constexpr double kFlatDiffuse = 1.0 - kFlatAmbient;

/// ka and Ia of the ambient model: 1 each for now, so I = material colour.
/// Materials will carry their own ka (and kd, ks) later.
inline constexpr double kAmbientKa = 1.0;
inline constexpr double kAmbientIa = 1.0;

/// A distinct, stable colour per mesh id (linear RGB).
glm::dvec3 FalseColor(std::uint32_t mesh_id);

/// The world-space unit direction towards the flat model's light: fixed
/// relative to the camera, above its left shoulder (view-space (-0.4, 0.6, 1)
/// normalised; view space looks down -z, so +z points back at the eye).
/// Throws Error when the camera has no orientation.
glm::dvec3 CameraLightDirection(const scene::Camera& camera);

/// A triangle's three corners in world space.
struct WorldTriangle {
  glm::dvec3 p0, p1, p2;
};

/// The flat model's intensity of one face: kFlatAmbient + kFlatDiffuse ·
/// max(0, N·L), with N the unit face normal turned towards the eye (two-sided,
/// so open meshes are lit from whichever side is seen). A degenerate face has
/// no normal and gets the ambient term only.
double FlatIntensity(const WorldTriangle& triangle, const glm::dvec3& eye,
                     const glm::dvec3& light);

}  // namespace tessera::shade::detail
