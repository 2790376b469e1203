// Test oracle for segment clipping: the closed segment against the closed window in
// exact rational arithmetic (integer inputs, parameters t = q / p compared by
// cross-multiplying in __int128), plus the random segment families the tests sweep.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include "geometry/clip2d.h"

namespace tessera::geometry::testing {

struct ExactClip {
  bool visible = false;
  long double p0x = 0, p0y = 0, p1x = 0, p1y = 0;
};

struct Fraction {
  std::int64_t num = 0, den = 1;  // den > 0
  bool operator<(const Fraction& o) const {
    return static_cast<__int128>(num) * o.den < static_cast<__int128>(o.num) * den;
  }
};

/// Parametric intervals of the four half-planes, intersected exactly. Inputs must be
/// integers of magnitude below 2^30 (so p, q and their products fit).
inline ExactClip ExactIntegerClip(std::int64_t ax, std::int64_t ay, std::int64_t bx,
                                  std::int64_t by, const std::int64_t w[4]) {
  const std::int64_t dx = bx - ax, dy = by - ay;
  const std::int64_t p[4] = {-dx, dx, -dy, dy};
  const std::int64_t q[4] = {ax - w[0], w[2] - ax, ay - w[1], w[3] - ay};
  Fraction lo{0, 1}, hi{1, 1};
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0) {
      if (q[k] < 0) return {};
      continue;
    }
    const Fraction t = p[k] > 0 ? Fraction{q[k], p[k]} : Fraction{-q[k], -p[k]};
    if (p[k] < 0) {
      if (lo < t) lo = t;
    } else if (t < hi) {
      hi = t;
    }
  }
  if (hi < lo) return {};
  auto x = [&](Fraction t) { return ax + static_cast<long double>(t.num) * dx / t.den; };
  auto y = [&](Fraction t) { return ay + static_cast<long double>(t.num) * dy / t.den; };
  return {true, x(lo), y(lo), x(hi), y(hi)};
}

/// The clipper's answer matches the exact one: same visibility, endpoints within tol.
inline bool MatchesExact(const SegmentClip& r, const ExactClip& e, double tol) {
  if (r.visible != e.visible) return false;
  if (!e.visible) return true;
  auto near = [tol](double x, long double y) { return std::abs(x - double(y)) <= tol; };
  return near(r.p0.x, e.p0x) && near(r.p0.y, e.p0y) && near(r.p1.x, e.p1x) &&
         near(r.p1.y, e.p1y);
}

/// Small-grid integer segments: many points, axis-parallel segments, endpoints on the
/// window boundary and lines through its corners. Window corners are integers too.
struct GridCase {
  std::int64_t w[4];
  std::int64_t ax, ay, bx, by;
};

inline GridCase RandomGridCase(std::mt19937_64& rng, int grid) {
  std::uniform_int_distribution<int> coord(-grid, grid);
  GridCase c{};
  std::int64_t x0 = coord(rng), x1 = coord(rng), y0 = coord(rng), y1 = coord(rng);
  c.w[0] = std::min(x0, x1), c.w[2] = std::max(x0, x1);
  c.w[1] = std::min(y0, y1), c.w[3] = std::max(y0, y1);
  c.ax = coord(rng), c.ay = coord(rng), c.bx = coord(rng), c.by = coord(rng);
  switch (rng() % 8) {  // bias towards the degenerate families
    case 0: c.bx = c.ax, c.by = c.ay; break;             // a point
    case 1: c.by = c.ay; break;                          // horizontal
    case 2: c.bx = c.ax; break;                          // vertical
    case 3: c.ax = c.w[rng() % 2 ? 0 : 2]; break;        // endpoint on a vertical edge
    case 4: {                                            // through a corner
      const std::int64_t cx = c.w[rng() % 2 ? 0 : 2], cy = c.w[rng() % 2 ? 1 : 3];
      c.bx = 2 * cx - c.ax, c.by = 2 * cy - c.ay;
      break;
    }
    default: break;
  }
  return c;
}

}  // namespace tessera::geometry::testing
