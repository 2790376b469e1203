// Segment against an axis-aligned window, the lecture's three variants ("Recorte de
// Segmento de Reta x Retângulo"): Cohen-Sutherland (4-bit outcodes), Liang-Barsky
// (parametric entering/leaving t with early rejection) and Nicholl-Lee-Nicholl
// (region tests on the first endpoint, then only the intersections that are needed).
// All three return the closed segment's part inside the closed window.
#include <algorithm>
#include <cmath>
#include <string>

#include "core/core.h"
#include "geometry/clip2d.h"

namespace tessera::geometry {
namespace {

// Outcode bits, one per half-plane of the window: inside = 0, outside = 1.
constexpr unsigned kLeft = 1, kRight = 2, kBottom = 4, kTop = 8;

unsigned Outcode(glm::dvec2 p, const Window& w) {
  unsigned code = 0;
  if (p.x < w.x_min) code |= kLeft;
  if (p.x > w.x_max) code |= kRight;
  if (p.y < w.y_min) code |= kBottom;
  if (p.y > w.y_max) code |= kTop;
  return code;
}

void Count(SegmentStats* stats, std::int64_t SegmentStats::*field, std::int64_t n = 1) {
  if (stats != nullptr) stats->*field += n;
}

// The point of the line a + t d on x = x (or y = y), the other coordinate computed
// from the line's original endpoint so that repeated clips of one segment agree, and
// clamped to the window's extent on that axis: the point is on the window boundary,
// so clamping only removes rounding (and guards d.x == 0 from rounding-level calls).
glm::dvec2 OnVertical(glm::dvec2 a, glm::dvec2 d, double x, double lo, double hi) {
  const double y = d.x != 0.0 ? a.y + ((x - a.x) * d.y) / d.x : a.y;
  return {x, std::clamp(y, lo, hi)};
}
glm::dvec2 OnHorizontal(glm::dvec2 a, glm::dvec2 d, double y, double lo, double hi) {
  const double x = d.y != 0.0 ? a.x + ((y - a.y) * d.x) / d.y : a.x;
  return {std::clamp(x, lo, hi), y};
}

double Cross(glm::dvec2 u, glm::dvec2 v) { return u.x * v.y - u.y * v.x; }

}  // namespace

void ValidateWindow(const Window& w) {
  if (!std::isfinite(w.x_min) || !std::isfinite(w.x_max) || !std::isfinite(w.y_min) ||
      !std::isfinite(w.y_max)) {
    Fail("clip window", "bounds must be finite numbers");
  }
  if (w.x_min > w.x_max || w.y_min > w.y_max) {
    Fail("clip window", "needs x_min <= x_max and y_min <= y_max");
  }
}

void ValidateSegment(glm::dvec2 a, glm::dvec2 b, const char* where) {
  if (!std::isfinite(a.x) || !std::isfinite(a.y) || !std::isfinite(b.x) ||
      !std::isfinite(b.y)) {
    Fail(where, "segment endpoints must be finite numbers");
  }
}

// Cohen-Sutherland: trivial accept when c1 | c2 == 0, trivial reject when c1 & c2 != 0,
// otherwise an outside endpoint is moved to the boundary of one half-plane it violates
// and the test repeats. Mathematically each endpoint moves at most twice; the bound of
// eight rounds stops a rounding ping-pong at a corner (then the segment misses it).
SegmentClip ClipCohenSutherland(glm::dvec2 a, glm::dvec2 b, const Window& w,
                                SegmentStats* stats) {
  const glm::dvec2 d = b - a;
  glm::dvec2 p[2] = {a, b};
  unsigned code[2] = {Outcode(a, w), Outcode(b, w)};
  if ((code[0] | code[1]) == 0) Count(stats, &SegmentStats::trivial_accept);
  if ((code[0] & code[1]) != 0) Count(stats, &SegmentStats::trivial_reject);
  for (int round = 0; round < 8; ++round) {
    if ((code[0] | code[1]) == 0) return {true, p[0], p[1]};
    if ((code[0] & code[1]) != 0) return {};
    const int i = code[0] != 0 ? 0 : 1;  // an endpoint outside
    Count(stats, &SegmentStats::intersections);
    if (code[i] & kLeft) {
      p[i] = OnVertical(a, d, w.x_min, -HUGE_VAL, HUGE_VAL);
    } else if (code[i] & kRight) {
      p[i] = OnVertical(a, d, w.x_max, -HUGE_VAL, HUGE_VAL);
    } else if (code[i] & kBottom) {
      p[i] = OnHorizontal(a, d, w.y_min, -HUGE_VAL, HUGE_VAL);
    } else {
      p[i] = OnHorizontal(a, d, w.y_max, -HUGE_VAL, HUGE_VAL);
    }
    code[i] = Outcode(p[i], w);
  }
  return {};
}

// Liang-Barsky: the visible part satisfies x_min <= x1 + t dx <= x_max and the same
// in y; t_k = q_k / p_k with p = (-dx, dx, -dy, dy), q = (x1 - x_min, x_max - x1,
// y1 - y_min, y_max - y1). p_k < 0 enters, p_k > 0 leaves, p_k = 0 is parallel (then
// q_k < 0 rejects). Early rejection as in the lecture's pseudo-code: an entering t
// beyond the current t_max, or a leaving t before the current t_min.
SegmentClip ClipLiangBarsky(glm::dvec2 a, glm::dvec2 b, const Window& w,
                            SegmentStats* stats) {
  const glm::dvec2 d = b - a;
  const double p[4] = {-d.x, d.x, -d.y, d.y};
  const double q[4] = {a.x - w.x_min, w.x_max - a.x, a.y - w.y_min, w.y_max - a.y};
  const double bound[4] = {w.x_min, w.x_max, w.y_min, w.y_max};
  double t_min = 0.0, t_max = 1.0;
  int enter_k = -1, leave_k = -1;  // the half-planes that set t_min and t_max
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0.0) {
      if (q[k] < 0.0) {
        Count(stats, &SegmentStats::trivial_reject);
        return {};
      }
      continue;
    }
    const double t = q[k] / p[k];
    if (p[k] < 0.0) {
      if (t > t_max) {
        Count(stats, &SegmentStats::trivial_reject);
        return {};
      }
      if (t > t_min) t_min = t, enter_k = k;
    } else {
      if (t < t_min) {
        Count(stats, &SegmentStats::trivial_reject);
        return {};
      }
      if (t < t_max) t_max = t, leave_k = k;
    }
  }
  if (enter_k < 0 && leave_k < 0) Count(stats, &SegmentStats::trivial_accept);
  // Substitute t; the coordinate of the half-plane that set t is exactly its bound.
  auto at = [&](double t, int k, glm::dvec2 end) {
    if (k < 0) return end;
    Count(stats, &SegmentStats::intersections);
    glm::dvec2 r = a + t * d;
    if (k < 2) r.x = bound[k]; else r.y = bound[k];
    return glm::dvec2{std::clamp(r.x, w.x_min, w.x_max), std::clamp(r.y, w.y_min, w.y_max)};
  };
  return {true, at(t_min, enter_k, a), at(t_max, leave_k, b)};
}

namespace {

// Nicholl-Lee-Nicholl works in a canonical frame where the first endpoint is inside,
// in the left edge region or in the bottom-left corner region; negating x or y and
// swapping the axes (all exact in floating point) map the other six regions there.
struct Frame {
  bool swap = false, neg_x = false, neg_y = false;
  glm::dvec2 To(glm::dvec2 p) const {
    if (swap) std::swap(p.x, p.y);
    if (neg_x) p.x = -p.x;
    if (neg_y) p.y = -p.y;
    return p;
  }
  glm::dvec2 From(glm::dvec2 p) const {
    if (neg_y) p.y = -p.y;
    if (neg_x) p.x = -p.x;
    if (swap) std::swap(p.x, p.y);
    return p;
  }
  Window To(const Window& w) const {
    const glm::dvec2 lo = To(glm::dvec2{w.x_min, w.y_min});
    const glm::dvec2 hi = To(glm::dvec2{w.x_max, w.y_max});
    return {std::min(lo.x, hi.x), std::min(lo.y, hi.y), std::max(lo.x, hi.x),
            std::max(lo.y, hi.y)};
  }
};

Frame CanonicalFrame(unsigned code) {
  Frame f;
  if (code == kRight) f.neg_x = true;
  if (code == kBottom) f.swap = true;
  if (code == kTop) f.swap = f.neg_x = true;
  if (code == (kLeft | kTop)) f.neg_y = true;
  if (code == (kRight | kBottom)) f.neg_x = true;
  if (code == (kRight | kTop)) f.neg_x = f.neg_y = true;
  return f;
}

// Leaving point of a segment from a (inside, or already entered) towards an outside b:
// the edge is found by comparing d with the rays from a to the corners, so exactly one
// intersection is computed. cross(c - a, d) > 0: d turns counter-clockwise past c.
glm::dvec2 Exit(glm::dvec2 a, glm::dvec2 d, glm::dvec2 b, const Window& w) {
  const glm::dvec2 tl{w.x_min, w.y_max}, tr{w.x_max, w.y_max};
  const glm::dvec2 br{w.x_max, w.y_min}, bl{w.x_min, w.y_min};
  const unsigned code = Outcode(b, w);
  auto vertical = [&](double x) { return OnVertical(a, d, x, w.y_min, w.y_max); };
  auto horizontal = [&](double y) { return OnHorizontal(a, d, y, w.x_min, w.x_max); };
  switch (code) {
    case kLeft: return vertical(w.x_min);
    case kRight: return vertical(w.x_max);
    case kBottom: return horizontal(w.y_min);
    case kTop: return horizontal(w.y_max);
    case kLeft | kTop: return Cross(tl - a, d) > 0.0 ? vertical(w.x_min) : horizontal(w.y_max);
    case kRight | kTop: return Cross(tr - a, d) > 0.0 ? horizontal(w.y_max) : vertical(w.x_max);
    case kRight | kBottom:
      return Cross(br - a, d) > 0.0 ? vertical(w.x_max) : horizontal(w.y_min);
    default: return Cross(bl - a, d) > 0.0 ? horizontal(w.y_min) : vertical(w.x_min);
  }
}

SegmentClip NllCanonical(glm::dvec2 a, glm::dvec2 b, const Window& w, SegmentStats* stats) {
  const glm::dvec2 d = b - a;
  const unsigned code_a = Outcode(a, w), code_b = Outcode(b, w);
  const glm::dvec2 tl{w.x_min, w.y_max}, br{w.x_max, w.y_min}, bl{w.x_min, w.y_min};
  if (code_a == 0) {
    if (code_b == 0) {
      Count(stats, &SegmentStats::trivial_accept);
      return {true, a, b};
    }
    Count(stats, &SegmentStats::intersections);
    return {true, a, Exit(a, d, b, w)};
  }
  // a is left of the window (code_a is kLeft or kLeft | kBottom). The window lies in
  // the cone between the rays a->top-left and a->bottom-right (a->bottom-left for the
  // edge region); outside the cone, or b on a's side of an edge, the segment misses.
  const bool corner = code_a != kLeft;
  const bool beside = b.x < w.x_min || (corner && b.y < w.y_min);
  const glm::dvec2 low = corner ? br : bl;
  if (beside || Cross(tl - a, d) > 0.0 || Cross(low - a, d) < 0.0) {
    Count(stats, &SegmentStats::trivial_reject);
    return {};
  }
  // Enters through the left edge unless (corner region) d passes below bottom-left.
  const bool left = !corner || Cross(bl - a, d) >= 0.0;
  const glm::dvec2 in = left ? OnVertical(a, d, w.x_min, w.y_min, w.y_max)
                             : OnHorizontal(a, d, w.y_min, w.x_min, w.x_max);
  Count(stats, &SegmentStats::intersections);
  if (code_b == 0) return {true, in, b};
  Count(stats, &SegmentStats::intersections);
  return {true, in, Exit(a, d, b, w)};
}

}  // namespace

SegmentClip ClipNichollLeeNicholl(glm::dvec2 a, glm::dvec2 b, const Window& w,
                                  SegmentStats* stats) {
  const Frame frame = CanonicalFrame(Outcode(a, w));
  SegmentClip r = NllCanonical(frame.To(a), frame.To(b), frame.To(w), stats);
  if (r.visible) r.p0 = frame.From(r.p0), r.p1 = frame.From(r.p1);
  return r;
}

}  // namespace tessera::geometry
