// Precision splitting (see split.h). Cuts are computed so that two triangles
// sharing an edge cut it at bit-identical points, keeping the pieces
// watertight: the view-volume clip interpolates from the inside vertex
// (geometry's Sutherland-Hodgman), the slab cut from the shallower end.
#include "truth/detail/split.h"

#include <algorithm>
#include <cmath>

#include "truth/detail/filter.h"

namespace tessera::truth::detail {
namespace {

constexpr std::uint16_t kOutsideMask = 0x3F;
constexpr std::uint16_t kNonFinite = 0x80;
constexpr int kSlabShift = 8;
// Rays start 2 px inside the clip edges of the widened volume.
constexpr double kMarginPx = 2.0;

// Slab k holds view depths [near·2^k, near·2^(k+1)); ilogb is exact.
int SlabOf(double w, double near) { return std::ilogb(w / near); }

struct RingPoint {
  glm::dvec3 p;
  glm::dvec3 bary;
  int lo, hi;  // the slabs the point belongs to (two for points on a boundary)
};

// The clipped polygon's boundary with every slab-boundary crossing inserted.
std::vector<RingPoint> SlabRing(const ViewVolume& v,
                                const std::vector<geometry::ClipVertex>& poly) {
  std::vector<RingPoint> ring;
  const std::size_t n = poly.size();
  for (std::size_t i = 0; i < n; ++i) {
    const geometry::ClipVertex& a = poly[i];
    const geometry::ClipVertex& b = poly[(i + 1) % n];
    const glm::dvec3 pa(a.position), pb(b.position);
    const double wa = glm::dot(v.forward, pa), wb = glm::dot(v.forward, pb);
    const int ka = SlabOf(wa, v.near);
    ring.push_back({pa, a.bary, wa == std::ldexp(v.near, ka) ? ka - 1 : ka, ka});
    if (wa == wb) continue;
    // Interpolate from the shallower end whichever way the polygon walks the
    // edge, so a shared edge is cut identically in both of its triangles.
    const bool up = wa < wb;
    const glm::dvec3& p_lo = up ? pa : pb;
    const glm::dvec3& p_hi = up ? pb : pa;
    const glm::dvec3& b_lo = up ? a.bary : b.bary;
    const glm::dvec3& b_hi = up ? b.bary : a.bary;
    const double w_lo = std::min(wa, wb), w_hi = std::max(wa, wb);
    const int first = SlabOf(w_lo, v.near) + 1, last = SlabOf(w_hi, v.near);
    for (int step = 0; step <= last - first; ++step) {
      const int j = up ? first + step : last - step;
      const double c = std::ldexp(v.near, j);
      if (!(c > w_lo && c < w_hi)) continue;
      const double t = (c - w_lo) / (w_hi - w_lo);
      ring.push_back({p_lo + t * (p_hi - p_lo), b_lo + t * (b_hi - b_lo), j - 1, j});
    }
  }
  return ring;
}

void EmitFan(const std::vector<const RingPoint*>& piece, std::uint32_t prim, Pieces& out) {
  for (std::size_t i = 1; i + 1 < piece.size(); ++i) {
    std::array<glm::dvec3, 3> stored;
    int k = 0;
    for (const RingPoint* q : {piece[0], piece[i], piece[i + 1]}) {
      stored[k++] = glm::dvec3(glm::vec3(q->p));
      out.indices.push_back(static_cast<std::uint32_t>(out.vertices.size() / 3));
      out.vertices.push_back(static_cast<float>(q->p.x));
      out.vertices.push_back(static_cast<float>(q->p.y));
      out.vertices.push_back(static_cast<float>(q->p.z));
      out.bary.push_back(glm::dvec2(q->bary.y, q->bary.z));
    }
    out.prim.push_back(prim);
    out.piece_ill.push_back(IllConditioned(stored[0], stored[1], stored[2]) ? 1 : 0);
  }
}

}  // namespace

ViewVolume MakeViewVolume(const RayFrame& frame, const scene::Camera& camera) {
  ViewVolume v;
  const glm::dvec3 right = frame.world_from_view[0];
  const glm::dvec3 up = frame.world_from_view[1];
  v.forward = -frame.world_from_view[2];
  v.near = camera.near;
  // |x_v| <= sx·w with sx the ndc half-width widened by the margin (2/W per px).
  const double sx = frame.tan_x * (1.0 + 2.0 * kMarginPx / frame.width);
  const double sy = frame.tan_y * (1.0 + 2.0 * kMarginPx / frame.height);
  const auto plane = [](const glm::dvec3& n, double offset) {
    return geometry::ClipPlane(glm::dvec4(n, 0.0), offset);
  };
  v.planes = {plane(sx * v.forward - right, 0.0),   plane(sx * v.forward + right, 0.0),
              plane(sy * v.forward - up, 0.0),      plane(sy * v.forward + up, 0.0),
              plane(v.forward, -0.5 * camera.near), plane(-v.forward, 2.0 * camera.far)};
  return v;
}

std::uint16_t VertexCode(const ViewVolume& volume, const glm::dvec3& p) {
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return kNonFinite;
  std::uint16_t code = 0;
  for (std::size_t i = 0; i < volume.planes.size(); ++i) {
    if (volume.planes[i].Distance(glm::dvec4(p, 1.0)) < 0.0) code |= std::uint16_t(1u << i);
  }
  // Depths within the volume give slabs -1 .. log2(2 far / near) < 64.
  const double w = glm::dot(volume.forward, p);
  const int slab = w > 0.0 ? std::clamp(SlabOf(w, volume.near) + 1, 0, 127) : 0;
  return static_cast<std::uint16_t>(code | (slab << kSlabShift));
}

bool NeedsSplit(std::uint16_t c0, std::uint16_t c1, std::uint16_t c2) {
  if ((c0 | c1 | c2) & kNonFinite) return false;   // Embree skips such triangles
  if (c0 & c1 & c2 & kOutsideMask) return false;   // no ray can reach it
  if ((c0 | c1 | c2) & kOutsideMask) return true;  // crosses a side of the volume
  return (c0 >> kSlabShift) != (c1 >> kSlabShift) || (c0 >> kSlabShift) != (c2 >> kSlabShift);
}

void SplitTriangle(const ViewVolume& volume, const std::array<glm::dvec3, 3>& p, std::uint32_t prim,
                   Pieces& out) {
  std::vector<geometry::ClipVertex> poly = {{glm::dvec4(p[0], 1.0), glm::dvec3(1.0, 0.0, 0.0)},
                                            {glm::dvec4(p[1], 1.0), glm::dvec3(0.0, 1.0, 0.0)},
                                            {glm::dvec4(p[2], 1.0), glm::dvec3(0.0, 0.0, 1.0)}};
  std::vector<geometry::ClipVertex> scratch;
  if (!geometry::ClipPolygon(poly, volume.planes, scratch)) return;
  const std::vector<RingPoint> ring = SlabRing(volume, poly);
  int lo = ring.front().lo, hi = ring.front().hi;
  for (const RingPoint& q : ring) {
    lo = std::min(lo, q.lo);
    hi = std::max(hi, q.hi);
  }
  std::vector<const RingPoint*> piece;
  for (int k = lo; k <= hi; ++k) {
    piece.clear();
    for (const RingPoint& q : ring) {
      if (q.lo <= k && k <= q.hi) piece.push_back(&q);
    }
    EmitFan(piece, prim, out);
  }
}

}  // namespace tessera::truth::detail
