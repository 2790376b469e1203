// Camera tests: the projection's window depth per format against core's
// WindowDepth (near/far endpoints, monotonicity), the target at the image
// centre, frustum side planes on the image border, and ValidateCamera.
#include <cmath>
#include <numbers>

#include "scene_test_util.h"

namespace tessera::scene {
namespace {

constexpr DepthFormat kFormats[] = {DepthFormat::kF32Reversed, DepthFormat::kF32,
                                    DepthFormat::kU24, DepthFormat::kU16};

glm::dvec4 ClipOfView(const glm::dmat4& projection, double x, double y, double z) {
  return projection * glm::dvec4(x, y, z, 1.0);
}

TEST(SceneCamera, WindowDepthMatchesCoreAtNearFarAndBetween) {
  for (const auto& [near, far] : {std::pair{0.1, 100.0}, std::pair{1e-4, 1e5}, {2.0, 3.0}}) {
    Camera camera;
    camera.near = near;
    camera.far = far;
    for (DepthFormat format : kFormats) {
      const glm::dmat4 p = ProjectionMatrix(camera, 16.0 / 9.0, format);
      const bool reversed = format == DepthFormat::kF32Reversed;
      const glm::dvec4 at_near = ClipOfView(p, 0, 0, -near);
      const glm::dvec4 at_far = ClipOfView(p, 0, 0, -far);
      EXPECT_NEAR(at_near.z / at_near.w, reversed ? 1.0 : 0.0, 1e-12);
      EXPECT_NEAR(at_far.z / at_far.w, reversed ? 0.0 : 1.0, 1e-12);
      double previous = reversed ? 2.0 : -1.0;
      for (int i = 0; i <= 200; ++i) {
        // Log-spaced view depths from near to far.
        const double w = near * std::pow(far / near, i / 200.0);
        const glm::dvec4 clip = ClipOfView(p, 0.3 * w, -0.2 * w, -w);
        EXPECT_NEAR(clip.w, w, 1e-12 * w);
        const double d = clip.z / clip.w;
        EXPECT_NEAR(d, WindowDepth(format, near, far, w), 1e-9);
        if (i > 0) {
          EXPECT_TRUE(reversed ? d < previous : d > previous) << w;
        }
        previous = d;
      }
    }
  }
}

TEST(SceneCamera, TargetProjectsToTheImageCentre) {
  Camera camera;
  camera.eye = {3.0, -2.0, 7.5};
  camera.target = {-1.0, 0.5, 0.25};
  camera.up = {0.2, 1.0, 0.1};
  const int width = 1920, height = 1080;
  const glm::dmat4 vp = ProjectionMatrix(camera, double(width) / height, DepthFormat::kF32) *
                        ViewMatrix(camera);
  const glm::dvec4 clip = vp * glm::dvec4(camera.target, 1.0);
  const glm::dvec2 s = ClipToScreen(clip.x, clip.y, clip.w, width, height);
  EXPECT_NEAR(s.x, width / 2.0, 1e-9);
  EXPECT_NEAR(s.y, height / 2.0, 1e-9);
  // The view looks down -z: the target is at distance |target - eye|.
  const glm::dvec4 view = ViewMatrix(camera) * glm::dvec4(camera.target, 1.0);
  EXPECT_NEAR(view.z, -glm::length(camera.target - camera.eye), 1e-12);
}

TEST(SceneCamera, FrustumSidePlanesLandOnTheImageBorder) {
  for (double fov : {10.0, 45.0, 90.0, 150.0}) {
    Camera camera;
    camera.fov_y_deg = fov;
    const int width = 640, height = 480;
    const double aspect = double(width) / height;
    const glm::dmat4 p = ProjectionMatrix(camera, aspect, DepthFormat::kF32Reversed);
    const double t = std::tan(fov * std::numbers::pi / 360.0);
    const double z = -7.0;
    const struct {
      double x, y, sx, sy;
    } cases[] = {{t * aspect * 7, 0, width, height / 2.0},  // right plane
                 {-t * aspect * 7, 0, 0, height / 2.0},     // left plane
                 {0, t * 7, width / 2.0, 0},                // top plane: y down on screen
                 {0, -t * 7, width / 2.0, height}};         // bottom plane
    for (const auto& c : cases) {
      const glm::dvec4 clip = ClipOfView(p, c.x, c.y, z);
      const glm::dvec2 s = ClipToScreen(clip.x, clip.y, clip.w, width, height);
      EXPECT_NEAR(s.x, c.sx, 1e-9) << fov;
      EXPECT_NEAR(s.y, c.sy, 1e-9) << fov;
    }
  }
}

TEST(SceneCamera, ViewMatrixIsRightHandedLookAt) {
  Camera camera;  // eye (0, 0.6, 3) looking at the origin, up +y
  const glm::dmat4 v = ViewMatrix(camera);
  const glm::dvec4 eye = v * glm::dvec4(camera.eye, 1.0);
  EXPECT_NEAR(glm::length(glm::dvec3(eye)), 0.0, 1e-12);
  // +x world stays to the right (+x view), higher points go up (+y view).
  EXPECT_GT((v * glm::dvec4(1, 0, 0, 1)).x, 0.0);
  EXPECT_GT((v * glm::dvec4(0, 1, 0, 1)).y, (v * glm::dvec4(0, 0, 0, 1)).y);
  EXPECT_NEAR(glm::determinant(glm::dmat3(v)), 1.0, 1e-12);
}

TEST(SceneCamera, ValidateCameraRejectsUnusableCameras) {
  const Camera good;
  EXPECT_NO_THROW(ValidateCamera(good, 1920, 1080, "cam"));
  auto with = [&](auto change) {
    Camera c = good;
    change(c);
    return c;
  };
  EXPECT_ERROR(ValidateCamera(good, 0, 1080, "cam"), "cam", "image.width");
  EXPECT_ERROR(ValidateCamera(good, 1920, -5, "cam"), "cam", "image.height");
  EXPECT_ERROR(ValidateCamera(good, 70000, 10, "cam"), "cam", "image.width");
  EXPECT_ERROR(ValidateCamera(with([](Camera& c) { c.near = 0; }), 8, 8, "cam"), "camera.near");
  EXPECT_ERROR(ValidateCamera(with([](Camera& c) { c.near = -1; }), 8, 8, "cam"), "camera.near");
  EXPECT_ERROR(ValidateCamera(with([](Camera& c) { c.far = c.near; }), 8, 8, "cam"),
               "camera.far");
  EXPECT_ERROR(ValidateCamera(with([](Camera& c) { c.fov_y_deg = 0; }), 8, 8, "cam"),
               "camera.fov_y_deg");
  EXPECT_ERROR(ValidateCamera(with([](Camera& c) { c.fov_y_deg = 180; }), 8, 8, "cam"),
               "camera.fov_y_deg");
  EXPECT_ERROR(ValidateCamera(with([](Camera& c) { c.target = c.eye; }), 8, 8, "cam"),
               "same point");
  EXPECT_ERROR(ValidateCamera(with([](Camera& c) { c.up = c.target - c.eye; }), 8, 8, "cam"),
               "parallel");
  EXPECT_ERROR(ValidateCamera(with([](Camera& c) { c.up = {0, 0, 0}; }), 8, 8, "cam"), "zero");
  EXPECT_ERROR(ValidateCamera(with([](Camera& c) { c.eye.x = NAN; }), 8, 8, "cam"), "finite");
  EXPECT_ERROR(ValidateCamera(with([](Camera& c) { c.far = INFINITY; }), 8, 8, "cam"),
               "camera.far");
}

}  // namespace
}  // namespace tessera::scene
