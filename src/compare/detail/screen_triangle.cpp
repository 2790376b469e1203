// Screen triangles for mismatch classification (see screen_triangle.h). All
// in double: the classes are defined on the exact geometry, not on either
// renderer's arithmetic.
#include "compare/detail/screen_triangle.h"

#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "geometry/geometry.h"

namespace tessera::compare::detail {
namespace {

double Cross(glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; }

double DistanceToSegment(glm::dvec2 p, glm::dvec2 a, glm::dvec2 b) {
  const glm::dvec2 ab = b - a;
  const double len2 = glm::dot(ab, ab);
  double t = len2 > 0.0 ? glm::dot(p - a, ab) / len2 : 0.0;
  t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
  return glm::length(p - (a + t * ab));
}

}  // namespace

TriangleCache::TriangleCache(const scene::Scene& scene, DepthFormat format)
    : scene_(scene),
      format_(format),
      view_(scene::ViewMatrix(scene.camera)),
      projection_(scene::ProjectionMatrix(
          scene.camera, static_cast<double>(scene.width) / scene.height, format)) {
  rays_ = scene::ViewRays(scene.camera, scene.width, scene.height);
}

const ScreenTriangle& TriangleCache::Get(std::uint32_t mesh, std::uint32_t prim) {
  const std::uint64_t key = (static_cast<std::uint64_t>(mesh) << 32) | prim;
  auto it = cache_.find(key);
  if (it == cache_.end()) it = cache_.emplace(key, Build(mesh, prim)).first;
  return it->second;
}

ScreenTriangle TriangleCache::Build(std::uint32_t mesh, std::uint32_t prim) const {
  const scene::Instance& instance = scene_.instances[mesh];
  const scene::Mesh& m = scene_.meshes[instance.mesh];
  std::array<glm::dvec3, 3> view_pos;
  std::vector<geometry::ClipVertex> polygon(3);
  for (int k = 0; k < 3; ++k) {
    const std::uint32_t v = m.indices[3 * static_cast<std::size_t>(prim) + k];
    const glm::dvec4 world = instance.model * glm::dvec4(m.x[v], m.y[v], m.z[v], 1.0);
    const glm::dvec4 view = view_ * world;
    view_pos[k] = glm::dvec3(view);
    glm::dvec3 bary(0.0);
    bary[k] = 1.0;
    polygon[k] = geometry::ClipVertex{projection_ * view, bary};
  }
  ScreenTriangle t;
  t.normal = glm::cross(view_pos[1] - view_pos[0], view_pos[2] - view_pos[0]);
  t.offset = glm::dot(t.normal, view_pos[0]);

  // d = A + B / w with |B| = n f / (f - n) in every format, and 1/w at screen
  // s is dot(normal, rays_.At(s)) / offset, affine in s; hence |∇d|.
  const double n = scene_.camera.near;
  const double f = scene_.camera.far;
  const double b = n * f / (f - n);
  const glm::dvec2 grad_inv_w(t.normal.x * rays_.tan_x() * 2.0 / scene_.width,
                              -t.normal.y * rays_.tan_y() * 2.0 / scene_.height);
  t.depth_gradient = t.offset != 0.0 ? b * glm::length(grad_inv_w) / std::fabs(t.offset)
                                     : std::numeric_limits<double>::infinity();

  // Clip space has 0 <= z <= w exactly on near <= w <= far for every depth
  // format (z/w is the window depth), so these two planes are the near/far
  // clip whatever the format.
  const std::array<geometry::ClipPlane, 2> planes = {
      geometry::ClipPlane(glm::dvec4(0.0, 0.0, 1.0, 0.0)),
      geometry::ClipPlane(glm::dvec4(0.0, 0.0, -1.0, 1.0))};
  std::vector<geometry::ClipVertex> scratch;
  if (geometry::ClipPolygon(polygon, planes, scratch)) {
    for (const geometry::ClipVertex& c : polygon) {
      t.polygon.push_back(scene::ClipToScreen(c.position.x, c.position.y, c.position.w,
                                              scene_.width, scene_.height));
    }
  }
  for (std::size_t i = 0; i < t.polygon.size(); ++i) {
    for (std::size_t j = i + 1; j < t.polygon.size(); ++j) {
      t.diameter = std::fmax(t.diameter, glm::length(t.polygon[i] - t.polygon[j]));
    }
  }
  return t;
}

double TriangleCache::WindowDepthAt(const ScreenTriangle& triangle, glm::dvec2 s) const {
  const double denom = glm::dot(triangle.normal, rays_.At(s));
  const double w = denom != 0.0 ? triangle.offset / denom : 0.0;
  if (!(w > 0.0) || !std::isfinite(w)) return std::numeric_limits<double>::quiet_NaN();
  return WindowDepth(format_, scene_.camera.near, scene_.camera.far, w);
}

double DistanceToBoundary(const std::vector<glm::dvec2>& polygon, glm::dvec2 p) {
  const std::size_t n = polygon.size();
  if (n == 0) return std::numeric_limits<double>::infinity();
  if (n == 1) return glm::length(p - polygon[0]);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    best = std::fmin(best, DistanceToSegment(p, polygon[i], polygon[(i + 1) % n]));
  }
  return best;
}

bool InsideConvex(const std::vector<glm::dvec2>& polygon, glm::dvec2 p) {
  const std::size_t n = polygon.size();
  if (n < 3) return false;
  double area2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) area2 += Cross(polygon[i], polygon[(i + 1) % n]);
  if (area2 == 0.0) return false;
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec2 a = polygon[i];
    const glm::dvec2 b = polygon[(i + 1) % n];
    if (Cross(b - a, p - a) * area2 < 0.0) return false;
  }
  return true;
}

}  // namespace tessera::compare::detail
