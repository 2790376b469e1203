// Primary rays of the truth: one per sample position, in camera-relative world
// space (origin at the eye). The direction's view-space z is -1, so the ray
// parameter t equals the view depth w = -z_view and [near, far] in t is
// exactly the rasterizer's near/far clip range.
#pragma once

#include <glm/glm.hpp>

#include "scene/scene.h"

namespace tessera::truth::detail {

struct RayFrame {
  glm::dmat3 world_from_view{1.0};  ///< rotation only: the origin is the eye
  double tan_x = 0.0;               ///< view-space x at ndc_x = 1 on the plane z = -1
  double tan_y = 0.0;               ///< view-space y at ndc_y = 1 on the plane z = -1
  int width = 0;
  int height = 0;
};

/// The ray frame of the scene's camera and image size (aspect = width/height).
RayFrame MakeRayFrame(const scene::Scene& scene);

/// Direction of the ray through screen position `s` (pixels, y down), in
/// camera-relative world space, computed in double.
inline glm::dvec3 SampleDirection(const RayFrame& frame, glm::dvec2 s) {
  const double ndc_x = 2.0 * s.x / frame.width - 1.0;
  const double ndc_y = 1.0 - 2.0 * s.y / frame.height;
  return frame.world_from_view * glm::dvec3(ndc_x * frame.tan_x, ndc_y * frame.tan_y, -1.0);
}

}  // namespace tessera::truth::detail
