// The pinhole camera: right-handed look-at view, a perspective projection
// whose clip z/w is exactly the window depth of each DepthFormat (core.h),
// the clip-to-screen mapping, and the checks that make a camera usable.
#include <cmath>
#include <cstdio>
#include <numbers>

#include <glm/gtc/matrix_transform.hpp>

#include "scene/scene.h"

namespace tessera::scene {

glm::dmat4 ViewMatrix(const Camera& camera) {
  return glm::lookAtRH(camera.eye, camera.target, camera.up);
}

glm::dmat4 ProjectionMatrix(const Camera& camera, double aspect, DepthFormat format) {
  const double f_y = 1.0 / std::tan(glm::radians(camera.fov_y_deg) / 2.0);
  const double n = camera.near;
  const double f = camera.far;
  // GLM is column-major: m[column][row]. Rows of the matrix:
  //   x_c = (f_y/aspect) x_v,  y_c = f_y y_v,  w_c = -z_v,  z_c = a z_v + b.
  // z_c/w_c = d(w) with w = -z_v:
  //   standard d = f(w-n)/((f-n)w) → z_c = f(w-n)/(f-n): a = -f/(f-n), b = -fn/(f-n)
  //   reversed d = n(f-w)/((f-n)w) → z_c = n(f-w)/(f-n): a = n/(f-n),  b = nf/(f-n)
  glm::dmat4 m(0.0);
  m[0][0] = f_y / aspect;
  m[1][1] = f_y;
  m[2][3] = -1.0;
  if (format == DepthFormat::kF32Reversed) {
    m[2][2] = n / (f - n);
    m[3][2] = n * f / (f - n);
  } else {
    m[2][2] = -f / (f - n);
    m[3][2] = -f * n / (f - n);
  }
  return m;
}

glm::dvec2 ClipToScreen(double x, double y, double w, int width, int height) {
  return glm::dvec2((x / w + 1.0) * 0.5 * width, (1.0 - y / w) * 0.5 * height);
}

ViewRays::ViewRays(const Camera& camera, int width, int height)
    : width_(width),
      height_(height),
      tan_y_(std::tan(camera.fov_y_deg * std::numbers::pi / 360.0)) {
  tan_x_ = tan_y_ * static_cast<double>(width) / height;
}

RayBarycentrics::RayBarycentrics(const std::array<glm::dvec3, 3>& q)
    : edge_planes_{glm::cross(q[1], q[2]), glm::cross(q[2], q[0]), glm::cross(q[0], q[1])} {}

glm::dvec3 RayBarycentrics::At(const glm::dvec3& view_ray) const {
  const glm::dvec3 volumes(glm::dot(view_ray, edge_planes_[0]),
                           glm::dot(view_ray, edge_planes_[1]),
                           glm::dot(view_ray, edge_planes_[2]));
  const double sum = (volumes.x + volumes.y) + volumes.z;
  if (sum == 0.0 || !std::isfinite(sum)) return glm::dvec3(1.0 / 3.0);
  return volumes / sum;
}

namespace {

std::string Number(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", v);
  return text;
}

bool Finite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

}  // namespace

void ValidateCamera(const Camera& camera, int width, int height, const std::string& where) {
  // 65536 px per side keeps width × height × 16 samples × 4 B arrays below
  // 2^38 B and every pixel coordinate exact in float with 8 sub-pixel bits.
  constexpr int kMaxSize = 65536;
  if (width <= 0 || width > kMaxSize) {
    Fail(where, "image.width must be in 1..65536 (got " + std::to_string(width) + ")");
  }
  if (height <= 0 || height > kMaxSize) {
    Fail(where, "image.height must be in 1..65536 (got " + std::to_string(height) + ")");
  }
  if (!Finite(camera.eye)) Fail(where, "camera.eye must be finite");
  if (!Finite(camera.target)) Fail(where, "camera.target must be finite");
  if (!Finite(camera.up)) Fail(where, "camera.up must be finite");
  if (!std::isfinite(camera.fov_y_deg) || camera.fov_y_deg <= 0.0 || camera.fov_y_deg >= 180.0) {
    Fail(where, "camera.fov_y_deg must be in (0, 180) degrees (got " +
                    Number(camera.fov_y_deg) + ")");
  }
  if (!std::isfinite(camera.near) || camera.near <= 0.0) {
    Fail(where, "camera.near must be > 0 (got " + Number(camera.near) + ")");
  }
  if (!std::isfinite(camera.far) || camera.far <= camera.near) {
    Fail(where, "camera.far must be greater than camera.near (got near " + Number(camera.near) +
                    ", far " + Number(camera.far) + ")");
  }
  const glm::dvec3 view = camera.target - camera.eye;
  if (glm::length(view) == 0.0) Fail(where, "camera.eye and camera.target are the same point");
  if (glm::length(camera.up) == 0.0) Fail(where, "camera.up is the zero vector");
  // sin of the angle between up and the view direction; below 1e-9 the
  // look-at basis (cross products) loses all precision.
  const double sine = glm::length(glm::cross(glm::normalize(view), glm::normalize(camera.up)));
  if (!(sine > 1e-9)) Fail(where, "camera.up is parallel to the view direction");
}

}  // namespace tessera::scene
