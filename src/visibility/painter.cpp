// Painter's algorithm (Newell, Newell and Sancha 1972; the lecture's depth
// sort): fragments sorted by farthest depth, each painted only when every
// unpainted fragment that overlaps it may be painted after it; otherwise the
// one that must come first is moved ahead, and cycles or interpenetrations are
// cut by a triangle's plane. Painting overwrites, back to front.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <queue>
#include <string>
#include <unordered_map>
#include <vector>

#include "visibility/detail/frame.h"
#include "visibility/detail/methods.h"
#include "visibility/detail/polygon.h"

namespace tessera::visibility::detail {

namespace {

// Bounds that keep the O(n²) worst case of the overlap tests from running
// away: decisions between two fragments, and fragments made by cuts.
constexpr std::int64_t kMaxTests = std::int64_t{1} << 28;
constexpr std::size_t kMaxFragmentsPerTriangle = 8;
constexpr std::size_t kMaxCycleScan = 64;  // cycle members searched for a cut
// A piece's screen polygon is widened by this many pixels on its cut lines,
// so that it holds every sample the per-sample side test gives the piece:
// that test rounds at ~1e-15 of the view coordinates, many orders smaller.
constexpr double kScreenMargin = 1e-6;

struct Fragment {
  std::uint32_t screen = 0;
  std::int32_t constraint = -1;
  std::uint32_t poly_begin = 0, poly_count = 0;     // view-space polygon
  std::uint32_t screen_begin = 0, screen_count = 0; // screen polygon holding its samples
  double near_w = 0.0, far_w = 0.0, scale = 0.0;
  bool alive = true;  // false once painted or replaced by its pieces
  std::int32_t stack_pos = -1;
  std::uint32_t stamp = 0;
};

enum class Order { kFirst, kOtherFirst, kCut };

class Painter {
 public:
  Painter(const Frame& frame, VisibilityBuffer& out, Stats& stats)
      : frame_(frame), out_(out), stats_(stats) {}

  void Run();

 private:
  std::span<const glm::dvec3> Poly(const Fragment& f) const {
    return {polys_.data() + f.poly_begin, f.poly_count};
  }
  std::span<const glm::dvec2> ScreenPoly(const Fragment& f) const {
    return {screen_polys_.data() + f.screen_begin, f.screen_count};
  }
  const OrientedPlane& PlaneOf(const Fragment& f) const {
    return planes_[frame_.screen[f.screen].source];
  }
  void AddFragment(std::uint32_t screen, std::int32_t constraint,
                   std::span<const glm::dvec3> poly, std::span<const glm::dvec2> screen_poly,
                   double scale);
  void MakeGrid();
  bool Overlap2D(const ScreenTriangle& a, const ScreenTriangle& b) const;
  Order Decide(const Fragment& t, const Fragment& q) const;
  bool Straddles(const Fragment& f, const Fragment& by) const;
  void Cut(std::uint32_t f, std::uint32_t by);
  bool ResolveCycle(std::uint32_t t, std::uint32_t q);
  // Calls visit(sx, sy) for the samples both fragments cover, until it
  // returns false.
  template <class Visit>
  void ForSharedSamples(const Fragment& a, const Fragment& b, Visit visit) const;
  // Whether the two fragments cover a common sample (the only place their
  // order shows).
  bool ShareASample(const Fragment& a, const Fragment& b) const;
  // Decide's answer from the samples both cover: kFirst when q is nearer at
  // every one where they differ, kOtherFirst when t is, kCut when that
  // changes between samples or they never differ.
  Order OrderBySamples(const Fragment& t, const Fragment& q) const;
  bool ReorderBySamples(std::uint32_t t, std::uint32_t q);
  // Scans the fragments overlapping stack top t; returns false if t may be painted.
  bool Blocked(std::uint32_t t);
  void ClearStack();

  const Frame& frame_;
  VisibilityBuffer& out_;
  Stats& stats_;
  std::vector<OrientedPlane> planes_;  // per source
  std::vector<Fragment> fragments_;
  std::vector<glm::dvec3> polys_;
  std::vector<glm::dvec2> screen_polys_;
  std::vector<Constraint> constraints_;
  std::vector<std::vector<std::uint32_t>> cells_;
  int cell_shift_ = 3, grid_w_ = 1, grid_h_ = 1;
  std::priority_queue<std::pair<double, std::int64_t>> heap_;  // (far_w, id)
  std::vector<std::uint32_t> stack_;
  // Pairs ordered by their samples (ReorderBySamples): key t << 32 | q.
  std::unordered_map<std::uint64_t, Order> by_samples_;
  std::uint32_t stamp_ = 0;
  std::size_t max_fragments_ = 0;
  std::vector<glm::dvec3> pos_, neg_;
  std::vector<glm::dvec2> screen_scratch_;
  std::int64_t tests_ = 0, splits_ = 0, cycles_ = 0, cycles_apart_ = 0, unresolved_ = 0;
  std::int64_t reordered_ = 0;
  std::int64_t moves_ = 0, written_ = 0;
};

void Painter::AddFragment(std::uint32_t screen, std::int32_t constraint,
                          std::span<const glm::dvec3> poly,
                          std::span<const glm::dvec2> screen_poly, double scale) {
  if (fragments_.size() >= max_fragments_) {
    Fail("--method painter", "more than " + std::to_string(max_fragments_) +
                                 " fragments after cutting cyclic or interpenetrating "
                                 "triangles (the limit is " +
                                 std::to_string(kMaxFragmentsPerTriangle) +
                                 " per triangle); use --method bsp or zbuffer");
  }
  Fragment f;
  f.screen = screen;
  f.constraint = constraint;
  f.poly_begin = static_cast<std::uint32_t>(polys_.size());
  f.poly_count = static_cast<std::uint32_t>(poly.size());
  f.near_w = INFINITY, f.far_w = -INFINITY;
  for (const glm::dvec3& p : poly) {
    f.near_w = std::min(f.near_w, -p.z);
    f.far_w = std::max(f.far_w, -p.z);
  }
  f.scale = scale;
  polys_.insert(polys_.end(), poly.begin(), poly.end());
  f.screen_begin = static_cast<std::uint32_t>(screen_polys_.size());
  f.screen_count = static_cast<std::uint32_t>(screen_poly.size());
  screen_polys_.insert(screen_polys_.end(), screen_poly.begin(), screen_poly.end());
  const auto id = static_cast<std::int64_t>(fragments_.size());
  // Farthest first; among equal depths the later submission first, so that
  // the earlier one is painted last and wins, as the z-buffer's ties do.
  heap_.push({f.far_w, id});
  fragments_.push_back(f);
}

void Painter::MakeGrid() {
  // Cells about the mean size of a triangle's box, so that a triangle meets
  // a handful of cells and a cell holds a handful of triangles per layer.
  double extent = 0.0;
  for (const ScreenTriangle& t : frame_.screen) {
    extent += std::max(t.px_max - t.px_min, t.py_max - t.py_min) + 1;
  }
  extent = frame_.screen.empty() ? 1.0 : extent / static_cast<double>(frame_.screen.size());
  const auto cell = std::bit_ceil(static_cast<unsigned>(std::clamp(extent, 4.0, 1024.0)));
  cell_shift_ = std::countr_zero(cell);
  grid_w_ = ((frame_.width - 1) >> cell_shift_) + 1;
  grid_h_ = ((frame_.height - 1) >> cell_shift_) + 1;
  cells_.assign(static_cast<std::size_t>(grid_w_) * grid_h_, {});
}

bool Painter::Overlap2D(const ScreenTriangle& a, const ScreenTriangle& b) const {
  if (&a == &b || a.source == b.source) return false;  // pieces of one fan are disjoint
  // Separating axes: the edges of both snapped triangles. Every sample a
  // covers has E + bias >= 0 for a's edge E, so if E + bias < 0 at all of b's
  // vertices (hence on all of b) no sample is covered by both.
  const auto separated = [](const ScreenTriangle& s, const ScreenTriangle& o) {
    for (const Edge& e : s.edges) {
      std::int64_t max_e = e.Evaluate(o.vx[0], o.vy[0]);
      max_e = std::max(max_e, e.Evaluate(o.vx[1], o.vy[1]));
      max_e = std::max(max_e, e.Evaluate(o.vx[2], o.vy[2]));
      if (max_e + e.bias < 0) return true;
    }
    return false;
  };
  return !separated(a, b) && !separated(b, a);
}

Order Painter::Decide(const Fragment& t, const Fragment& q) const {
  const OrientedPlane& tp = PlaneOf(t);
  const OrientedPlane& qp = PlaneOf(q);
  // Edge-on triangles cover only samples in the snapping band of their edges.
  if (tp.edge_on || qp.edge_on) return Order::kFirst;
  if (q.far_w <= t.near_w) return Order::kFirst;  // 1: q entirely nearer
  const ScreenTriangle& ts = frame_.screen[t.screen];
  const ScreenTriangle& qs = frame_.screen[q.screen];
  const auto [tx0, tx1] = std::minmax({ts.vx[0], ts.vx[1], ts.vx[2]});
  const auto [qx0, qx1] = std::minmax({qs.vx[0], qs.vx[1], qs.vx[2]});
  if (tx1 < qx0 || qx1 < tx0) return Order::kFirst;  // 2: x extents
  const auto [ty0, ty1] = std::minmax({ts.vy[0], ts.vy[1], ts.vy[2]});
  const auto [qy0, qy1] = std::minmax({qs.vy[0], qs.vy[1], qs.vy[2]});
  if (ty1 < qy0 || qy1 < ty0) return Order::kFirst;  // 3: y extents
  const double eps = kSideTolerance * std::max(t.scale, q.scale);
  const SideRange t_of_q = Sides(Poly(t), qp.plane);
  if (t_of_q.max <= eps) return Order::kFirst;  // 4: t behind q's plane
  const SideRange q_of_t = Sides(Poly(q), tp.plane);
  if (q_of_t.min >= -eps) return Order::kFirst;  // 5: q in front of t's plane
  // 6: projections disjoint. Uncut triangles exactly on the snapped grid;
  // pieces by the screen polygons that hold their samples.
  const bool overlap = (t.constraint < 0 && q.constraint < 0)
                           ? Overlap2D(ts, qs)
                           : ConvexOverlap(ScreenPoly(t), ScreenPoly(q));
  if (!overlap) return Order::kFirst;
  if (q_of_t.max <= eps || t_of_q.min >= -eps) return Order::kOtherFirst;
  return Order::kCut;  // t has points strictly on both sides of q's plane
}

bool Painter::Straddles(const Fragment& f, const Fragment& by) const {
  const OrientedPlane& p = PlaneOf(by);
  if (p.edge_on || PlaneOf(f).edge_on) return false;
  const double eps = kSideTolerance * std::max(f.scale, by.scale);
  const SideRange r = Sides(Poly(f), p.plane);
  return r.min < -eps && r.max > eps;
}

void Painter::Cut(std::uint32_t f, std::uint32_t by) {
  const Plane plane = PlaneOf(fragments_[by]).plane;
  SplitPolygon(Poly(fragments_[f]), plane, pos_, neg_);
  const Fragment& old = fragments_[f];
  const ScreenLine line = CutLine(frame_, frame_.sources[frame_.screen[old.screen].source].plane,
                                  plane);
  const std::vector<glm::dvec2> parent_screen(ScreenPoly(old).begin(), ScreenPoly(old).end());
  fragments_[f].alive = false;
  const std::uint32_t screen = old.screen;
  const std::int32_t parent = old.constraint;
  const double scale = old.scale;
  for (int side = 0; side < 2; ++side) {
    constraints_.push_back(Constraint{plane, side == 0, parent});
    const auto id = static_cast<std::uint32_t>(fragments_.size());
    ClipScreen(parent_screen, line, side == 0, kScreenMargin, screen_scratch_);
    AddFragment(screen, static_cast<std::int32_t>(constraints_.size() - 1),
                side == 0 ? pos_ : neg_, screen_scratch_, scale);
    const ScreenTriangle& s = frame_.screen[screen];
    for (int cy = s.py_min >> cell_shift_; cy <= s.py_max >> cell_shift_; ++cy) {
      for (int cx = s.px_min >> cell_shift_; cx <= s.px_max >> cell_shift_; ++cx) {
        cells_[static_cast<std::size_t>(cy) * grid_w_ + cx].push_back(id);
      }
    }
  }
  ++splits_;
}

template <class Visit>
void Painter::ForSharedSamples(const Fragment& a, const Fragment& b, Visit visit) const {
  const ScreenTriangle& sa = frame_.screen[a.screen];
  const ScreenTriangle& sb = frame_.screen[b.screen];
  // The pixels both may cover: the triangles' boxes and their screen
  // polygons' (which hold the pieces' samples).
  double x_lo = -INFINITY, x_hi = INFINITY, y_lo = -INFINITY, y_hi = INFINITY;
  for (const std::span<const glm::dvec2> poly : {ScreenPoly(a), ScreenPoly(b)}) {
    double px0 = INFINITY, px1 = -INFINITY, py0 = INFINITY, py1 = -INFINITY;
    for (const glm::dvec2& p : poly) {
      px0 = std::min(px0, p.x), px1 = std::max(px1, p.x);
      py0 = std::min(py0, p.y), py1 = std::max(py1, p.y);
    }
    x_lo = std::max(x_lo, px0), x_hi = std::min(x_hi, px1);
    y_lo = std::max(y_lo, py0), y_hi = std::min(y_hi, py1);
  }
  if (!(x_lo <= x_hi && y_lo <= y_hi)) return;
  const int px0 = std::max({sa.px_min, sb.px_min, static_cast<int>(std::floor(x_lo)) - 1});
  const int px1 = std::min({sa.px_max, sb.px_max, static_cast<int>(std::floor(x_hi)) + 1});
  const int py0 = std::max({sa.py_min, sb.py_min, static_cast<int>(std::floor(y_lo)) - 1});
  const int py1 = std::min({sa.py_max, sb.py_max, static_cast<int>(std::floor(y_hi)) + 1});
  const int bits = frame_.subpixel_bits;
  for (int py = py0; py <= py1; ++py) {
    for (int px = px0; px <= px1; ++px) {
      for (std::size_t k = 0; k < frame_.sample_x.size(); ++k) {
        const std::int64_t sx = (std::int64_t{px} << bits) + frame_.sample_x[k];
        const std::int64_t sy = (std::int64_t{py} << bits) + frame_.sample_y[k];
        if (CoversSample(frame_, sa, constraints_, a.constraint, sx, sy) &&
            CoversSample(frame_, sb, constraints_, b.constraint, sx, sy) && !visit(sx, sy)) {
          return;
        }
      }
    }
  }
}

bool Painter::ShareASample(const Fragment& a, const Fragment& b) const {
  bool shared = false;
  ForSharedSamples(a, b, [&](std::int64_t, std::int64_t) { return !(shared = true); });
  return shared;
}

Order Painter::OrderBySamples(const Fragment& t, const Fragment& q) const {
  const Plane& tp = frame_.sources[frame_.screen[t.screen].source].plane;
  const Plane& qp = frame_.sources[frame_.screen[q.screen].source].plane;
  int t_nearer = 0, q_nearer = 0;
  ForSharedSamples(t, q, [&](std::int64_t sx, std::int64_t sy) {
    const double x = std::ldexp(static_cast<double>(sx), -frame_.subpixel_bits);
    const double y = std::ldexp(static_cast<double>(sy), -frame_.subpixel_bits);
    // View depth -z along the sample's ray on each plane.
    const double wt = -PointOnPlane(frame_, tp, x, y).z, wq = -PointOnPlane(frame_, qp, x, y).z;
    t_nearer += wt < wq ? 1 : 0;
    q_nearer += wq < wt ? 1 : 0;
    return t_nearer == 0 || q_nearer == 0;
  });
  if (t_nearer > 0 && q_nearer == 0) return Order::kOtherFirst;
  if (q_nearer > 0 && t_nearer == 0) return Order::kFirst;
  return Order::kCut;
}

void Painter::ClearStack() {
  for (std::uint32_t s : stack_) fragments_[s].stack_pos = -1;
  stack_.clear();
}

bool Painter::ResolveCycle(std::uint32_t t, std::uint32_t q) {
  ++cycles_;
  // q waits (through the stack) for t and must also come before t: cut one
  // member of the cycle by another's plane, preferring the pair at hand.
  if (Straddles(fragments_[q], fragments_[t])) return Cut(q, t), true;
  if (Straddles(fragments_[t], fragments_[q])) return Cut(t, q), true;
  const std::size_t begin = static_cast<std::size_t>(fragments_[q].stack_pos);
  const std::size_t end = std::min(stack_.size(), begin + kMaxCycleScan);
  for (std::size_t i = begin; i < end; ++i) {
    for (std::size_t j = begin; j < end; ++j) {
      if (i != j && Straddles(fragments_[stack_[i]], fragments_[stack_[j]])) {
        return Cut(stack_[i], stack_[j]), true;
      }
    }
  }
  if (ReorderBySamples(t, q)) return true;
  ++unresolved_;  // no member crosses another's plane: painted as it stands, counted
  return false;
}

bool Painter::ReorderBySamples(std::uint32_t t, std::uint32_t q) {
  // No member of the cycle crosses another's plane, so some order in it is
  // not the samples' own: a pair whose pieces touch only along a cut line
  // (the overlap tests are conservative), or one judged from the polygons
  // while a sample both cover lies in the snapping band outside one of
  // them, where the planes order them the other way. That pair is ordered
  // by its samples from now on.
  const std::size_t begin = static_cast<std::size_t>(fragments_[q].stack_pos);
  const std::size_t end = std::min(stack_.size(), begin + kMaxCycleScan);
  for (std::size_t i = begin; i < end; ++i) {
    // The order that made the cycle: `later` waits for `first`.
    const std::uint32_t later = i + 1 < stack_.size() ? stack_[i] : t;
    const std::uint32_t first = i + 1 < stack_.size() ? stack_[i + 1] : q;
    // Apart (no common sample): neither waits for the other. Reversed (the
    // one waited for is nearer at their common samples): the order turns.
    const bool apart = !ShareASample(fragments_[later], fragments_[first]);
    if (apart || OrderBySamples(fragments_[later], fragments_[first]) == Order::kFirst) {
      by_samples_[std::uint64_t{later} << 32 | first] = Order::kFirst;
      by_samples_[std::uint64_t{first} << 32 | later] = apart ? Order::kFirst : Order::kOtherFirst;
      ++reordered_;
      return true;
    }
  }
  return false;
}

bool Painter::Blocked(std::uint32_t t) {
  const ScreenTriangle& s = frame_.screen[fragments_[t].screen];
  const std::uint32_t stamp = ++stamp_;
  fragments_[t].stamp = stamp;
  for (int cy = s.py_min >> cell_shift_; cy <= s.py_max >> cell_shift_; ++cy) {
    for (int cx = s.px_min >> cell_shift_; cx <= s.px_max >> cell_shift_; ++cx) {
      std::vector<std::uint32_t>& cell = cells_[static_cast<std::size_t>(cy) * grid_w_ + cx];
      std::erase_if(cell, [&](std::uint32_t id) { return !fragments_[id].alive; });
      for (std::uint32_t q : cell) {
        if (fragments_[q].stamp == stamp) continue;
        fragments_[q].stamp = stamp;
        if (++tests_ > kMaxTests) {
          Fail("--method painter", "more than " + std::to_string(kMaxTests) +
                                       " overlap tests (the depth sort is quadratic in "
                                       "overlapping triangles); use --method bsp or zbuffer");
        }
        const auto found = by_samples_.find(std::uint64_t{t} << 32 | q);
        const Order order =
            found != by_samples_.end() ? found->second : Decide(fragments_[t], fragments_[q]);
        if (order == Order::kFirst) continue;
        if (order == Order::kCut) {
          Cut(t, q);
          ClearStack();
          return true;
        }
        if (fragments_[q].stack_pos < 0) {
          ++moves_;
          fragments_[q].stack_pos = static_cast<std::int32_t>(stack_.size());
          stack_.push_back(q);
          return true;
        }
        // q closes a cycle. If t and q share no sample, the order between
        // them is no matter and the cycle is not one: the overlap tests are
        // conservative (pieces touch along their cut lines, widened by
        // kScreenMargin), so q is passed over and the scan goes on.
        if (!ShareASample(fragments_[t], fragments_[q])) {
          ++cycles_apart_;
          continue;
        }
        if (ResolveCycle(t, q)) {
          ClearStack();
          return true;
        }
        return false;  // unresolved cycle: t is painted now
      }
    }
  }
  return false;
}

void Painter::Run() {
  planes_.reserve(frame_.sources.size());
  for (const SourceTriangle& s : frame_.sources) {
    planes_.push_back(Orient(s.plane, MaxCoordinate(s.view)));
  }
  max_fragments_ = kMaxFragmentsPerTriangle * frame_.screen.size() + 4096;
  MakeGrid();
  for (std::size_t i = 0; i < frame_.screen.size(); ++i) {
    const ScreenTriangle& s = frame_.screen[i];
    const int bits = frame_.subpixel_bits;
    std::array<glm::dvec2, 3> corners;
    for (int k = 0; k < 3; ++k) {
      corners[k] = glm::dvec2(std::ldexp(static_cast<double>(s.vx[k]), -bits),
                              std::ldexp(static_cast<double>(s.vy[k]), -bits));
    }
    AddFragment(static_cast<std::uint32_t>(i), -1, s.view, corners, MaxCoordinate(s.view));
    for (int cy = s.py_min >> cell_shift_; cy <= s.py_max >> cell_shift_; ++cy) {
      for (int cx = s.px_min >> cell_shift_; cx <= s.px_max >> cell_shift_; ++cx) {
        cells_[static_cast<std::size_t>(cy) * grid_w_ + cx].push_back(
            static_cast<std::uint32_t>(i));
      }
    }
  }
  for (;;) {
    if (stack_.empty()) {
      while (!heap_.empty() && !fragments_[heap_.top().second].alive) heap_.pop();
      if (heap_.empty()) break;
      const auto id = static_cast<std::uint32_t>(heap_.top().second);
      fragments_[id].stack_pos = 0;
      stack_.push_back(id);
    }
    const std::uint32_t t = stack_.back();
    if (Blocked(t)) continue;
    Fragment& f = fragments_[t];
    written_ += PaintPiece(frame_, frame_.screen[f.screen], constraints_, f.constraint, out_);
    f.alive = false;
    f.stack_pos = -1;
    stack_.pop_back();
  }
  stats_.Add("painter.fragments", static_cast<std::int64_t>(fragments_.size()));
  stats_.Add("painter.tests", tests_);
  stats_.Add("painter.moves", moves_);
  stats_.Add("painter.splits", splits_);
  stats_.Add("painter.cycles", cycles_);
  stats_.Add("painter.cycles_apart", cycles_apart_);
  stats_.Add("painter.reordered", reordered_);
  stats_.Add("painter.unresolved", unresolved_);
  stats_.Add("samples.written", written_);
}

}  // namespace

void RenderPainter(const scene::Scene& scene, const RenderOptions& options,
                   const SamplePattern& pattern, VisibilityBuffer& out, Stats& stats) {
  const Frame frame = SetupFrame(scene, options, pattern, stats);
  ResetBuffer(scene, frame, pattern, out);
  ScopedTimer timer(stats, "painter.order_and_paint");
  Painter painter(frame, out, stats);
  painter.Run();
}

}  // namespace tessera::visibility::detail
