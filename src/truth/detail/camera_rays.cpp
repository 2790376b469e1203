// Ray frame of a camera (see camera_rays.h).
#include "truth/detail/camera_rays.h"

#include <cmath>
#include <numbers>

namespace tessera::truth::detail {

RayFrame MakeRayFrame(const scene::Scene& scene) {
  RayFrame frame;
  // ViewMatrix is a look-at: its upper 3x3 is orthonormal (view from world),
  // so its transpose is the exact inverse rotation.
  frame.world_from_view = glm::transpose(glm::dmat3(scene::ViewMatrix(scene.camera)));
  const double aspect = static_cast<double>(scene.width) / scene.height;
  frame.tan_y = std::tan(scene.camera.fov_y_deg * std::numbers::pi / 360.0);
  frame.tan_x = frame.tan_y * aspect;
  frame.width = scene.width;
  frame.height = scene.height;
  return frame;
}

}  // namespace tessera::truth::detail
