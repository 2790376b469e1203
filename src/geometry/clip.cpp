// Homogeneous Sutherland-Hodgman (lecture, "Algoritmo de Sutherland-Hodgman";
// Sutherland & Hodgman 1974): a convex polygon is clipped against one
// half-space at a time; each vertex inside is copied, each edge that changes
// side contributes its intersection point.
#include "geometry/geometry.h"

#include <utility>

namespace tessera::geometry {

double ClipPlane::Distance(const glm::dvec4& p) const {
  // Fixed operation order, so that the same point always gets the same
  // distance (shared edges must clip identically in every triangle).
  return ((normal.x * p.x + normal.y * p.y) + (normal.z * p.z + normal.w * p.w)) + offset;
}

namespace {

// The point where the edge from `inside` (distance d_in >= 0) to `outside`
// (d_out < 0) crosses the plane. Always interpolated from the inside vertex,
// whatever the direction in which the polygon walks the edge: two triangles
// sharing the edge then produce bit-identical intersection points.
ClipVertex Intersect(const ClipVertex& inside, double d_in, const ClipVertex& outside,
                     double d_out) {
  // d_in >= 0 > d_out, so the denominator is positive and t lies in [0, 1).
  const double t = d_in / (d_in - d_out);
  return ClipVertex{inside.position + t * (outside.position - inside.position),
                    inside.bary + t * (outside.bary - inside.bary)};
}

}  // namespace

void ClipPolygonToPlane(std::span<const ClipVertex> in, const ClipPlane& plane,
                        std::vector<ClipVertex>& out) {
  out.clear();
  const std::size_t n = in.size();
  if (n == 0) return;
  std::size_t prev = n - 1;
  double d_prev = plane.Distance(in[prev].position);
  for (std::size_t cur = 0; cur < n; ++cur) {
    const double d_cur = plane.Distance(in[cur].position);
    // Edge prev -> cur. A vertex exactly on the plane (d == 0) is inside and
    // is itself the crossing point, so no extra intersection is emitted for
    // it: it appears exactly once in the output.
    if (d_prev > 0.0 && d_cur < 0.0) {
      out.push_back(Intersect(in[prev], d_prev, in[cur], d_cur));
    } else if (d_prev < 0.0 && d_cur > 0.0) {
      out.push_back(Intersect(in[cur], d_cur, in[prev], d_prev));
    }
    if (d_cur >= 0.0) out.push_back(in[cur]);
    prev = cur;
    d_prev = d_cur;
  }
}

bool ClipPolygon(std::vector<ClipVertex>& polygon, std::span<const ClipPlane> planes,
                 std::vector<ClipVertex>& scratch) {
  for (const ClipPlane& plane : planes) {
    if (polygon.size() < 3) break;
    ClipPolygonToPlane(polygon, plane, scratch);
    std::swap(polygon, scratch);
  }
  if (polygon.size() < 3) {
    polygon.clear();
    return false;
  }
  return true;
}

}  // namespace tessera::geometry
