// The trace's intersection filter (see filter.h).
#include "truth/detail/filter.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace tessera::truth::detail {
namespace {

static_assert(offsetof(FilterContext, base) == 0);

// Tolerance of the double re-check, in units of the farthest vertex's
// distance from the eye: vertex rounding (2^-24 per coordinate) plus a few
// roundings in Embree's edge test; 16 leaves a wide margin.
constexpr double kToleranceUlps = 16.0;

// Distance from the line {s·dir} to the segment [a, b] (closest points of a
// line and a segment, the segment parameter clamped to [0, 1]).
double LineSegmentDistance(const glm::dvec3& dir, const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 e = b - a;
  const double dd = glm::dot(dir, dir), de = glm::dot(dir, e), ee = glm::dot(e, e);
  const double da = glm::dot(dir, a), ea = glm::dot(e, a);
  const double denom = dd * ee - de * de;
  double u = denom > 0.0 ? (de * da - dd * ea) / denom : 0.0;
  u = std::clamp(u, 0.0, 1.0);
  const glm::dvec3 q = a + u * e;
  const double s = glm::dot(dir, q) / dd;
  return glm::length(s * dir - q);
}

glm::dvec3 Vertex(const GeometryView& g, std::uint32_t prim, int k) {
  const float* v = g.vertices + 3 * static_cast<std::size_t>(g.indices[3 * prim + k]);
  return glm::dvec3(v[0], v[1], v[2]);
}

}  // namespace

bool RayMeetsTriangle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c,
                      const glm::dvec3& dir) {
  // Signed volumes of the ray with each edge (Plücker tests with the ray
  // origin at 0): the ray pierces the triangle when all have one sign. From
  // float inputs, double gets them to ~2^-50 relative: far finer than the
  // float noise this check exists to catch.
  const double u = glm::dot(glm::cross(a, b), dir);
  const double v = glm::dot(glm::cross(b, c), dir);
  const double w = glm::dot(glm::cross(c, a), dir);
  if ((u >= 0.0 && v >= 0.0 && w >= 0.0) || (u <= 0.0 && v <= 0.0 && w <= 0.0)) return true;
  const double reach = std::max({glm::length(a), glm::length(b), glm::length(c)});
  const double distance = std::min({LineSegmentDistance(dir, a, b), LineSegmentDistance(dir, b, c),
                                    LineSegmentDistance(dir, c, a)});
  return distance <= kToleranceUlps * std::ldexp(reach, -24);
}

bool IllConditioned(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  constexpr double kMinSin = 0.125;
  const double la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
  if (!(la > 0.0 && lb > 0.0 && lc > 0.0)) return true;
  const glm::dvec3 ua = a / la, ub = b / lb, uc = c / lc;
  // Normals of the great circles through each projected edge; the corner
  // angle between two of them is the angle between their planes.
  const glm::dvec3 nab = glm::cross(ua, ub), nbc = glm::cross(ub, uc), nca = glm::cross(uc, ua);
  const double lab = glm::length(nab), lbc = glm::length(nbc), lca = glm::length(nca);
  if (!(lab > 0.0 && lbc > 0.0 && lca > 0.0)) return true;
  const double sin_a = glm::length(glm::cross(nca, nab)) / (lca * lab);
  const double sin_b = glm::length(glm::cross(nab, nbc)) / (lab * lbc);
  const double sin_c = glm::length(glm::cross(nbc, nca)) / (lbc * lca);
  return std::min({sin_a, sin_b, sin_c}) < kMinSin;
}

void HitFilter(const RTCFilterFunctionNArguments* args) {
  const auto* context = reinterpret_cast<const FilterContext*>(args->context);
  const unsigned n = args->N;
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] == 0) continue;
    const std::uint32_t geom = RTCHitN_geomID(args->hit, n, i);
    const std::uint32_t prim = RTCHitN_primID(args->hit, n, i);
    const GeometryView& g = context->geometries[geom];
    if (TestBit(g.replaced, prim)) {
      args->valid[i] = 0;
      continue;
    }
    const glm::dvec3 dir(RTCRayN_dir_x(args->ray, n, i), RTCRayN_dir_y(args->ray, n, i),
                         RTCRayN_dir_z(args->ray, n, i));
    if (context->cull != Cull::kNone) {
      // Embree's Ng = (v1 - v0) × (v2 - v0) of the stored (already model-
      // transformed) vertices; a CCW-in-NDC front face has Ng towards the
      // eye, against the ray. Edge-on hits have zero screen area and go.
      const glm::dvec3 ng(RTCHitN_Ng_x(args->hit, n, i), RTCHitN_Ng_y(args->hit, n, i),
                          RTCHitN_Ng_z(args->hit, n, i));
      const double facing = glm::dot(ng, dir);
      const bool front = context->cull == Cull::kKeepCcw ? facing < 0.0 : facing > 0.0;
      if (!front) {
        args->valid[i] = 0;
        continue;
      }
    }
    if (TestBit(g.recheck, prim) &&
        !RayMeetsTriangle(Vertex(g, prim, 0), Vertex(g, prim, 1), Vertex(g, prim, 2), dir)) {
      args->valid[i] = 0;
    }
  }
}

}  // namespace tessera::truth::detail
