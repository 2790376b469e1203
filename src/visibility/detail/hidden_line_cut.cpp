// Cutting edges against triangles (Roberts-style object-space hidden-line
// removal, done on the z-buffer's screen triangles): every occluder gives a
// parameter interval computed exactly from signs of edge functions at the
// segment's ends and an affine depth difference; a sweep over the sorted
// interval ends yields the visible and hidden pieces.
#include "visibility/detail/hidden_line_cut.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>

namespace tessera::visibility::detail {

namespace {

// Same range as the z-buffer's snap (frame.cpp): |coordinate| < 2^30 units.
double GuardBandPx(int bits) { return std::ldexp(1.0, 30 - bits) - 1.0; }

// Values at one end of a projected segment; d, 1/w and bary/w are affine in
// screen position along it, so any point interpolates them linearly.
struct End {
  glm::dvec2 s{0.0};
  double d = 0.0, iw = 0.0;
  glm::dvec3 bary_iw{0.0};
};

End Lerp(const End& a, const End& b, double t) {
  return End{a.s + t * (b.s - a.s), a.d + t * (b.d - a.d), a.iw + t * (b.iw - a.iw),
             a.bary_iw + t * (b.bary_iw - a.bary_iw)};
}

// Liang-Barsky: restricts [t0, t1] to where lo <= a + t (b - a) <= hi.
bool ClipRange(double a, double b, double lo, double hi, double& t0, double& t1) {
  const double d = b - a;
  if (d == 0.0) return a >= lo && a <= hi;
  double ta = (lo - a) / d, tb = (hi - a) / d;
  if (ta > tb) std::swap(ta, tb);
  t0 = std::max(t0, ta);
  t1 = std::min(t1, tb);
  return t0 < t1;
}

// The edge clipped to near <= w <= far, projected and snapped, then clipped
// to the image plus a 1-pixel margin. False when nothing remains.
bool ProjectEdge(const CutContext& c, const DrawnEdge& e, End& a, End& b) {
  double u0 = 0.0, u1 = 1.0;
  if (!ClipRange(e.clip_p.w, e.clip_q.w, c.near, c.far, u0, u1)) return false;
  const Frame& f = *c.frame;
  const double guard = GuardBandPx(f.subpixel_bits);
  const auto end_at = [&](double u) {
    const glm::dvec4 p = e.clip_p + u * (e.clip_q - e.clip_p);
    End end;
    end.s = scene::ClipToScreen(p.x, p.y, p.w, f.width, f.height);
    if (std::abs(end.s.x) <= guard && std::abs(end.s.y) <= guard) {
      for (int k = 0; k < 2; ++k) {
        end.s[k] =
            std::ldexp(static_cast<double>(std::llround(std::ldexp(end.s[k], f.subpixel_bits))),
                       -f.subpixel_bits);
      }
    }
    end.d = p.z / p.w;
    end.iw = 1.0 / p.w;
    glm::dvec3 bary(0.0);
    bary[e.slot_p] = 1.0 - u;
    bary[e.slot_q] += u;
    end.bary_iw = bary * end.iw;
    return end;
  };
  const End pa = end_at(u0), pb = end_at(u1);
  double t0 = 0.0, t1 = 1.0;
  if (!ClipRange(pa.s.x, pb.s.x, -1.0, f.width + 1.0, t0, t1) ||
      !ClipRange(pa.s.y, pb.s.y, -1.0, f.height + 1.0, t0, t1)) {
    return false;
  }
  a = t0 == 0.0 ? pa : Lerp(pa, pb, t0);
  b = t1 == 1.0 ? pb : Lerp(pa, pb, t1);
  return a.s != b.s;
}

// The interval [lo, hi] of t where screen triangle `t` hides the segment:
// inside its closed edge half-planes (signs of the affine edge functions,
// evaluated in long double: 64-bit mantissas hold the products of two 31-bit
// fixed-point differences exactly at snapped ends) and nearer than the edge
// by more than the depth tolerance. Snapping moves the triangle's and the
// edge's vertices by up to h·√2 each (h = 2^-(bits+1) px), so a surface
// through the edge (a coplanar neighbour, a face sharing an end) may seem
// nearer by up to |∇d|·2h·√2; 2^-40 absorbs the rounding of d in [0, 1].
bool HiddenInterval(const Frame& f, const ScreenTriangle& t, const End& a, const End& b, double& lo,
                    double& hi) {
  lo = 0.0, hi = 1.0;
  const long double ax = std::ldexp(a.s.x, f.subpixel_bits),
                    ay = std::ldexp(a.s.y, f.subpixel_bits);
  const long double bx = std::ldexp(b.s.x, f.subpixel_bits),
                    by = std::ldexp(b.s.y, f.subpixel_bits);
  for (const Edge& e : t.edges) {
    const long double ea = e.dx * (ay - e.y0) - e.dy * (ax - e.x0);
    const long double eb = e.dx * (by - e.y0) - e.dy * (bx - e.x0);
    if (ea >= 0 && eb >= 0) continue;
    if (ea < 0 && eb < 0) return false;
    const double cut = static_cast<double>(ea / (ea - eb));
    if (ea < 0) {
      lo = std::max(lo, cut);
    } else {
      hi = std::min(hi, cut);
    }
  }
  if (!(lo < hi)) return false;
  const double sign = f.format == DepthFormat::kF32Reversed ? 1.0 : -1.0;
  const double h = std::ldexp(1.0, -(f.subpixel_bits + 1));
  const double tol = std::hypot(t.ddx, t.ddy) * 2.0 * h * std::sqrt(2.0) + std::ldexp(1.0, -40);
  const auto margin = [&](const End& p) {
    const double d_tri = t.d0 + ((p.s.x - t.x0) * t.ddx + (p.s.y - t.y0) * t.ddy);
    return sign * (d_tri - p.d) - tol;
  };
  const double ga = margin(a), gb = margin(b);
  if (ga <= 0.0 && gb <= 0.0) return false;
  if (ga < 0.0 || gb < 0.0) {
    const double cut = ga / (ga - gb);
    if (ga < 0.0) {
      lo = std::max(lo, cut);
    } else {
      hi = std::min(hi, cut);
    }
  }
  return lo < hi;
}

bool IsFaceOfEdge(const CutContext& c, const DrawnEdge& e, const SourceTriangle& s) {
  if (s.mesh != e.mesh) return false;
  for (std::uint32_t k = 0; k < e.num_faces; ++k) {
    if (c.edges->faces[e.first_face + k] == s.prim) return true;
  }
  return false;
}

void AddPiece(const CutContext& c, std::uint32_t e_index, const End& a, const End& b,
              std::int64_t occluder, std::vector<EdgePiece>& out) {
  const DrawnEdge& e = c.edges->edges[e_index];
  EdgePiece p;
  p.a = a.s, p.b = b.s;
  p.depth_a = a.d, p.depth_b = b.d;
  p.inv_w_a = a.iw, p.inv_w_b = b.iw;
  p.bary_a = a.bary_iw / a.iw, p.bary_b = b.bary_iw / b.iw;
  p.mesh = e.mesh, p.prim = e.prim, p.other_prim = e.other_prim;
  p.edge = e_index;
  p.kind = e.kind;
  p.visible = occluder < 0;
  if (occluder >= 0) {
    const SourceTriangle& s = c.frame->sources[c.frame->screen[occluder].source];
    p.occluder_mesh = s.mesh, p.occluder_prim = s.prim;
  }
  out.push_back(p);
}

// Sweeps the sorted interval ends; between consecutive distinct ends the
// state is visible or hidden by the lowest-index active triangle (the
// earliest submitted, deterministic). Runs with one state become one piece.
void EmitPieces(const CutContext& c, std::uint32_t e_index, const End& a, const End& b,
                CutScratch& scratch, std::vector<EdgePiece>& out) {
  auto& events = scratch.events;
  events.clear();
  for (const CutScratch::Interval& i : scratch.intervals) {
    events.push_back({i.lo, static_cast<std::int64_t>(i.triangle) + 1});
    events.push_back({i.hi, -static_cast<std::int64_t>(i.triangle) - 1});
  }
  std::sort(events.begin(), events.end());
  std::set<std::int64_t> active;
  double start = 0.0;
  std::int64_t state = -1;  // -1 visible, else the occluding screen triangle
  std::size_t k = 0;
  while (true) {
    const double pos = k < events.size() ? events[k].first : 1.0;
    for (; k < events.size() && events[k].first == pos; ++k) {
      const std::int64_t ev = events[k].second;
      if (ev > 0) {
        active.insert(ev - 1);
      } else {
        active.erase(-ev - 1);
      }
    }
    const std::int64_t next = active.empty() ? -1 : *active.begin();
    if (next != state || pos >= 1.0) {
      if (pos > start) {
        AddPiece(c, e_index, start == 0.0 ? a : Lerp(a, b, start), pos >= 1.0 ? b : Lerp(a, b, pos),
                 state, out);
      }
      start = pos;
      state = next;
    }
    if (pos >= 1.0) break;
  }
}

}  // namespace

TriangleGrid::TriangleGrid(const Frame& frame) {
  double area = 0.0;
  std::int64_t n = 0;
  for (const ScreenTriangle& t : frame.screen) {
    if (t.px_max < t.px_min || t.py_max < t.py_min) continue;
    area += static_cast<double>(t.px_max - t.px_min + 1) * (t.py_max - t.py_min + 1);
    ++n;
  }
  // Cells about the mean triangle box keep a cell's list short; a power of
  // two from 4 to 1024 px, doubled while the entries exceed 8 per triangle
  // plus 2^20 (large triangles spanning many cells).
  cell_px_ = 4;
  while (cell_px_ < 1024 && n > 0 && cell_px_ * cell_px_ < area / n) cell_px_ *= 2;
  const auto count = [&](int c) {
    std::int64_t entries = 0;
    for (const ScreenTriangle& t : frame.screen) {
      if (t.px_max < t.px_min || t.py_max < t.py_min) continue;
      entries += static_cast<std::int64_t>(t.px_max / c - t.px_min / c + 1) *
                 (t.py_max / c - t.py_min / c + 1);
    }
    return entries;
  };
  while (cell_px_ < 1024 && count(cell_px_) > 8 * n + (1 << 20)) cell_px_ *= 2;
  cols_ = (frame.width + cell_px_ - 1) / cell_px_;
  rows_ = (frame.height + cell_px_ - 1) / cell_px_;
  first_.assign(static_cast<std::size_t>(cols_) * rows_ + 1, 0);
  const auto for_cells = [&](const ScreenTriangle& t, auto&& fn) {
    if (t.px_max < t.px_min || t.py_max < t.py_min) return;
    for (int cy = t.py_min / cell_px_; cy <= t.py_max / cell_px_; ++cy) {
      for (int cx = t.px_min / cell_px_; cx <= t.px_max / cell_px_; ++cx) {
        fn(static_cast<std::size_t>(cy) * cols_ + cx);
      }
    }
  };
  for (const ScreenTriangle& t : frame.screen)
    for_cells(t, [&](std::size_t c) { ++first_[c + 1]; });
  for (std::size_t c = 1; c < first_.size(); ++c) first_[c] += first_[c - 1];
  items_.resize(first_.back());
  std::vector<std::uint32_t> fill(first_.begin(), first_.end() - 1);
  for (std::size_t i = 0; i < frame.screen.size(); ++i) {
    for_cells(frame.screen[i],
              [&](std::size_t c) { items_[fill[c]++] = static_cast<std::uint32_t>(i); });
  }
  stamp_.assign(frame.screen.size(), 0);
}

void TriangleGrid::Candidates(glm::dvec2 a, glm::dvec2 b, std::vector<std::uint32_t>& out) {
  out.clear();
  if (++stamp_id_ == 0) {  // wrapped: forget every stamp
    std::fill(stamp_.begin(), stamp_.end(), 0);
    stamp_id_ = 1;
  }
  const double c = cell_px_;
  const auto cell = [&](double v, int n) {
    return static_cast<int>(std::clamp(std::floor(v / c), 0.0, static_cast<double>(n - 1)));
  };
  const double y_min = std::min(a.y, b.y), y_max = std::max(a.y, b.y);
  for (int cy = cell(y_min, rows_); cy <= cell(y_max, rows_); ++cy) {
    // The segment's x range inside this row of cells (padded against rounding).
    const double y0 = std::max(y_min, cy * c), y1 = std::min(y_max, (cy + 1) * c);
    double x0 = std::min(a.x, b.x), x1 = std::max(a.x, b.x);
    if (b.y != a.y) {
      const double xa = a.x + (y0 - a.y) / (b.y - a.y) * (b.x - a.x);
      const double xb = a.x + (y1 - a.y) / (b.y - a.y) * (b.x - a.x);
      x0 = std::max(x0, std::min(xa, xb) - 1e-6);
      x1 = std::min(x1, std::max(xa, xb) + 1e-6);
    }
    for (int cx = cell(x0, cols_); cx <= cell(x1, cols_); ++cx) {
      const std::size_t k = static_cast<std::size_t>(cy) * cols_ + cx;
      for (std::uint32_t i = first_[k]; i < first_[k + 1]; ++i) {
        if (stamp_[items_[i]] == stamp_id_) continue;
        stamp_[items_[i]] = stamp_id_;
        out.push_back(items_[i]);
      }
    }
  }
  std::sort(out.begin(), out.end());
}

std::int64_t CutEdge(const CutContext& c, std::uint32_t e_index, TriangleGrid& grid,
                     CutScratch& scratch, std::vector<EdgePiece>& out) {
  const DrawnEdge& e = c.edges->edges[e_index];
  End a, b;
  if (!ProjectEdge(c, e, a, b)) return 0;
  grid.Candidates(a.s, b.s, scratch.candidates);
  scratch.intervals.clear();
  std::int64_t tests = 0;
  for (std::uint32_t i : scratch.candidates) {
    const ScreenTriangle& t = c.frame->screen[i];
    if (IsFaceOfEdge(c, e, c.frame->sources[t.source])) continue;
    ++tests;
    double lo = 0.0, hi = 0.0;
    if (HiddenInterval(*c.frame, t, a, b, lo, hi)) scratch.intervals.push_back({lo, hi, i});
  }
  EmitPieces(c, e_index, a, b, scratch, out);
  return tests;
}

}  // namespace tessera::visibility::detail
