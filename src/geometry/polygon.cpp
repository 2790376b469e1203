// Polygon against a convex polygon, the lecture's Sutherland-Hodgman ("Algoritmo de
// Sutherland-Hodgman"): the subject is clipped successively against each half-plane
// of the clip polygon. The plain form keeps ghost edges; the component form removes
// them with the lecture's alpha/beta labelling ("Eliminando Arestas Fantasmas").
#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "core/core.h"
#include "geometry/clip2d.h"

namespace tessera::geometry {
namespace {

double Cross(glm::dvec2 u, glm::dvec2 v) { return u.x * v.y - u.y * v.x; }

// One half-plane of the clip polygon: p is inside when Cross(dir, p - origin) >= 0,
// i.e. on the left of a counter-clockwise clip edge.
struct HalfPlane {
  glm::dvec2 origin, dir;
  double Distance(glm::dvec2 p) const { return Cross(dir, p - origin); }
};

void ValidateRing(std::span<const glm::dvec2> ring, const char* what) {
  for (std::size_t i = 0; i < ring.size(); ++i) {
    if (!std::isfinite(ring[i].x) || !std::isfinite(ring[i].y)) {
      Fail(what, "vertex " + std::to_string(i) + " is not a finite number");
    }
  }
}

// Validates the clip polygon (finite, convex, with area) and returns its edges as
// half-planes in counter-clockwise order; zero-length edges are skipped.
std::vector<HalfPlane> ConvexHalfPlanes(std::span<const glm::dvec2> clip) {
  ValidateRing(clip, "clip polygon");
  const double area = SignedArea(clip);
  if (clip.size() < 3 || !(std::abs(area) > 0.0)) Fail("clip polygon", "has no area");
  std::vector<glm::dvec2> ccw(clip.begin(), clip.end());
  if (area < 0.0) std::reverse(ccw.begin(), ccw.end());
  std::vector<HalfPlane> planes;
  for (std::size_t i = 0; i < ccw.size(); ++i) {
    const glm::dvec2 dir = ccw[(i + 1) % ccw.size()] - ccw[i];
    if (dir != glm::dvec2(0.0)) planes.push_back({ccw[i], dir});
  }
  // Convex: every vertex on the inside of every edge, and the turns add up to one
  // revolution (a star pentagon has left turns only, but winds twice).
  double turning = 0.0;
  for (std::size_t i = 0; i < planes.size(); ++i) {
    const HalfPlane& next = planes[(i + 1) % planes.size()];
    turning += std::atan2(Cross(planes[i].dir, next.dir), glm::dot(planes[i].dir, next.dir));
    for (const glm::dvec2& p : ccw) {
      if (planes[i].Distance(p) < 0.0) {
        Fail("clip polygon", "is not convex (edge " + std::to_string(i) + ")");
      }
    }
  }
  if (std::abs(turning - 2.0 * M_PI) > 1e-6) Fail("clip polygon", "is not convex (winds)");
  return planes;
}

// The intersection of edge (in, out) with the plane, computed from the inside vertex.
glm::dvec2 Intersect(glm::dvec2 in, double d_in, glm::dvec2 out, double d_out) {
  return in + (d_in / (d_in - d_out)) * (out - in);
}

void ClipToHalfPlane(const Ring& in, const HalfPlane& plane, Ring& out) {
  out.clear();
  for (std::size_t i = 0; i < in.size(); ++i) {
    const glm::dvec2 s = in[i], e = in[(i + 1) % in.size()];
    const double ds = plane.Distance(s), de = plane.Distance(e);
    if (de >= 0.0) {
      if (ds < 0.0) out.push_back(Intersect(e, de, s, ds));
      out.push_back(e);
    } else if (ds >= 0.0) {
      out.push_back(Intersect(s, ds, e, de));
    }
  }
}

// Removes repeated consecutive vertices (including last == first).
void DropRepeats(Ring& ring) {
  ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
  while (ring.size() > 1 && ring.front() == ring.back()) ring.pop_back();
}

// A maximal run of inside vertices, opened by its beta (outside -> inside) point and
// closed by its alpha (inside -> outside) point, both on the clip line.
struct Chain {
  Ring points;         // beta first, alpha last
  double beta_s = 0.0, alpha_s = 0.0;  // positions along the clip line
};

std::vector<Chain> InsideChains(const Ring& ring, const HalfPlane& plane) {
  const std::size_t n = ring.size();
  std::vector<double> d(n);
  for (std::size_t i = 0; i < n; ++i) d[i] = plane.Distance(ring[i]);
  // The lecture starts the walk at an outside vertex so that every chain is whole.
  const std::size_t start = std::find_if(d.begin(), d.end(), [](double x) { return x < 0; }) -
                            d.begin();
  std::vector<Chain> chains;
  auto along = [&](glm::dvec2 p) { return glm::dot(p - plane.origin, plane.dir); };
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = (start + k) % n, j = (i + 1) % n;
    if (d[i] < 0.0 && d[j] >= 0.0) {  // beta
      chains.emplace_back();
      const glm::dvec2 beta = d[j] == 0.0 ? ring[j] : Intersect(ring[j], d[j], ring[i], d[i]);
      chains.back().points.push_back(beta);
      chains.back().beta_s = along(beta);
    }
    if (d[j] >= 0.0) chains.back().points.push_back(ring[j]);
    if (d[j] >= 0.0 && d[(j + 1) % n] < 0.0) {  // alpha
      const std::size_t o = (j + 1) % n;
      const glm::dvec2 alpha = d[j] == 0.0 ? ring[j] : Intersect(ring[j], d[j], ring[o], d[o]);
      chains.back().points.push_back(alpha);
      chains.back().alpha_s = along(alpha);
    }
  }
  return chains;
}

// Joins each chain's alpha to the beta that follows it along the clip line (the
// result is counter-clockwise with the inside on the left of the line's direction, so
// the joining edges run forwards). The lecture's rule "join each alpha to the last
// beta seen" is this pairing when the chains do not nest; sorting makes it hold for
// nested chains too. A parenthesis stack pairs ties and degenerate runs; the pairing
// is a permutation, so following it always closes the cycles.
std::vector<Ring> JoinChains(std::vector<Chain>& chains) {
  struct Event { double s; int kind; std::size_t chain; };  // kind 0 alpha, 1 beta
  std::vector<Event> events;
  for (std::size_t c = 0; c < chains.size(); ++c) {
    events.push_back({chains[c].alpha_s, 0, c});
    events.push_back({chains[c].beta_s, 1, c});
  }
  std::sort(events.begin(), events.end(), [](const Event& x, const Event& y) {
    return x.s != y.s ? x.s < y.s : x.kind != y.kind ? x.kind < y.kind : x.chain < y.chain;
  });
  std::vector<std::size_t> next(chains.size(), chains.size()), pending, loose_betas;
  for (const Event& e : events) {
    if (e.kind == 0) {
      pending.push_back(e.chain);
    } else if (!pending.empty()) {
      next[pending.back()] = e.chain;
      pending.pop_back();
    } else {
      loose_betas.push_back(e.chain);
    }
  }
  for (std::size_t i = 0; i < pending.size(); ++i) next[pending[i]] = loose_betas[i];
  std::vector<Ring> rings;
  std::vector<bool> used(chains.size(), false);
  for (std::size_t c = 0; c < chains.size(); ++c) {
    if (used[c]) continue;
    Ring ring;
    for (std::size_t k = c; !used[k]; k = next[k]) {
      used[k] = true;
      ring.insert(ring.end(), chains[k].points.begin(), chains[k].points.end());
    }
    DropRepeats(ring);
    if (ring.size() >= 3 && SignedArea(ring) > 0.0) rings.push_back(std::move(ring));
  }
  return rings;
}

}  // namespace

double SignedArea(std::span<const glm::dvec2> ring) {
  // Shoelace relative to the first vertex, which keeps the products small.
  double twice = 0.0;
  for (std::size_t i = 1; i + 1 < ring.size(); ++i) {
    twice += Cross(ring[i] - ring[0], ring[i + 1] - ring[0]);
  }
  return 0.5 * twice;
}

double TotalArea(std::span<const Ring> rings) {
  double sum = 0.0;
  for (const Ring& r : rings) sum += SignedArea(r);
  return sum;
}

Ring ClipSutherlandHodgman(std::span<const glm::dvec2> subject,
                           std::span<const glm::dvec2> clip) {
  const std::vector<HalfPlane> planes = ConvexHalfPlanes(clip);
  ValidateRing(subject, "subject polygon");
  Ring ring(subject.begin(), subject.end()), scratch;
  for (const HalfPlane& plane : planes) {
    ClipToHalfPlane(ring, plane, scratch);
    std::swap(ring, scratch);
    if (ring.empty()) break;
  }
  DropRepeats(ring);
  return ring;
}

std::vector<Ring> ClipSutherlandHodgmanComponents(std::span<const glm::dvec2> subject,
                                                  std::span<const glm::dvec2> clip) {
  const std::vector<HalfPlane> planes = ConvexHalfPlanes(clip);
  ValidateRing(subject, "subject polygon");
  Ring start(subject.begin(), subject.end());
  DropRepeats(start);
  if (SignedArea(start) < 0.0) std::reverse(start.begin(), start.end());
  std::vector<Ring> parts;
  if (start.size() >= 3) parts.push_back(std::move(start));
  for (const HalfPlane& plane : planes) {
    std::vector<Ring> next;
    for (const Ring& part : parts) {
      const bool any_out = std::any_of(part.begin(), part.end(),
                                       [&](glm::dvec2 p) { return plane.Distance(p) < 0.0; });
      if (!any_out) {
        next.push_back(part);
        continue;
      }
      std::vector<Chain> chains = InsideChains(part, plane);
      for (Ring& r : JoinChains(chains)) next.push_back(std::move(r));
    }
    parts = std::move(next);
  }
  return parts;
}

}  // namespace tessera::geometry
