// Any polygon against any polygon, after the lecture's Weiler-Atherton ("Algoritmo de
// Weiler-Atherton"): each boundary is doubled into an inside and an outside
// circulation, intersection points are computed, the circulations are stitched there
// and classified. Here that is: split both boundaries at every point where they meet,
// give every boundary piece the inside/outside state of both polygons on its left and
// right (its two circulations), keep the pieces whose two sides differ under the set
// operation, and stitch them into rings with the result on their left.
//
// Degeneracies are decided exactly, without perturbation: vertices are integers below
// 2^29, so orientations (< 2^62) and parameter comparisons (< 2^123) are exact in
// __int128. Vertices on edges and collinear overlaps split edges at the integer
// vertices themselves; an edge shared by both polygons becomes one piece that carries
// both boundaries. Only proper crossings create new points; they are unique (the edges
// of one polygon must not cross), so there is no snapping and no tolerance.
// Classification casts an axis-parallel ray from a piece's midpoint (long double; the
// midpoint is strictly off every other boundary) with the half-open crossing rule.
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <utility>

#include "core/core.h"
#include "geometry/clip2d.h"

namespace tessera::geometry {
namespace {

using I128 = __int128;
using IPoint = glm::i64vec2;

I128 Orient(IPoint a, IPoint b, IPoint c) {
  return I128(b.x - a.x) * (c.y - a.y) - I128(b.y - a.y) * (c.x - a.x);
}

int Sign(I128 v) { return (v > 0) - (v < 0); }

// A parameter t = num / den along a segment, den > 0; exact comparisons.
struct Param {
  std::int64_t num = 0, den = 1;
  bool operator<(const Param& o) const { return I128(num) * o.den < I128(o.num) * den; }
};

// p strictly inside segment (a, b), given that it is collinear with it.
bool StrictlyBetween(IPoint a, IPoint b, IPoint p) {
  const std::int64_t d = (p.x - a.x) * (b.x - a.x) + (p.y - a.y) * (b.y - a.y);
  const std::int64_t len2 = (b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y);
  return d > 0 && d < len2;
}

Param ParamOf(IPoint a, IPoint b, IPoint p) {
  return {(p.x - a.x) * (b.x - a.x) + (p.y - a.y) * (b.y - a.y),
          (b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y)};
}

struct Segment {
  IPoint p, q;
  int ring = 0, edge = 0;  // where it came from, for error messages
};

struct Split {
  Param t;
  int node = 0;
};

// The boundary of one polygon as non-overlapping segments between its own vertices.
std::vector<Segment> BoundarySegments(const Polygon& polygon, const std::string& where) {
  std::vector<Segment> raw;
  std::vector<IPoint> vertices;
  for (std::size_t r = 0; r < polygon.size(); ++r) {
    const auto& ring = polygon[r];
    for (std::size_t i = 0; i < ring.size(); ++i) {
      const IPoint p = ring[i], q = ring[(i + 1) % ring.size()];
      if (std::max(std::abs(p.x), std::abs(p.y)) > kMaxPolygonCoordinate) {
        Fail(where, "ring " + std::to_string(r) + " vertex " + std::to_string(i) +
                        " is outside +-2^29 (scale the coordinates down)");
      }
      vertices.push_back(p);
      if (p != q) raw.push_back({p, q, int(r), int(i)});
    }
  }
  // Split at the polygon's own vertices lying on an edge, so that overlapping edges
  // become identical pieces; even-odd then cancels pieces that occur an even number
  // of times (a doubled edge bounds nothing).
  std::sort(vertices.begin(), vertices.end(),
            [](IPoint a, IPoint b) { return a.x != b.x ? a.x < b.x : a.y < b.y; });
  vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
  using Key = std::pair<std::int64_t, std::int64_t>;
  std::map<std::pair<Key, Key>, std::pair<int, Segment>> pieces;  // parity, piece
  for (const Segment& s : raw) {
    std::vector<std::pair<Param, IPoint>> cuts = {{{0, 1}, s.p}, {{1, 1}, s.q}};
    for (IPoint v : vertices) {
      if (Orient(s.p, s.q, v) == 0 && StrictlyBetween(s.p, s.q, v)) {
        cuts.push_back({ParamOf(s.p, s.q, v), v});
      }
    }
    std::sort(cuts.begin(), cuts.end(),
              [](const auto& x, const auto& y) { return x.first < y.first; });
    for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
      IPoint a = cuts[i].second, b = cuts[i + 1].second;
      if (b.x < a.x || (b.x == a.x && b.y < a.y)) std::swap(a, b);
      auto& entry = pieces[{{a.x, a.y}, {b.x, b.y}}];
      entry.first ^= 1;
      entry.second = {a, b, s.ring, s.edge};
    }
  }
  std::vector<Segment> out;
  for (const auto& [key, entry] : pieces) {
    if (entry.first) out.push_back(entry.second);
  }
  return out;
}

bool ProperlyCross(const Segment& a, const Segment& b) {
  return Sign(Orient(a.p, a.q, b.p)) * Sign(Orient(a.p, a.q, b.q)) < 0 &&
         Sign(Orient(b.p, b.q, a.p)) * Sign(Orient(b.p, b.q, a.q)) < 0;
}

void RejectSelfCrossings(const std::vector<Segment>& segs, const std::string& where) {
  for (std::size_t i = 0; i < segs.size(); ++i) {
    for (std::size_t j = i + 1; j < segs.size(); ++j) {
      if (ProperlyCross(segs[i], segs[j])) {
        Fail(where, "ring " + std::to_string(segs[i].ring) + " edge " +
                        std::to_string(segs[i].edge) + " crosses ring " +
                        std::to_string(segs[j].ring) + " edge " + std::to_string(segs[j].edge) +
                        "; edges of one polygon may touch but not cross");
      }
    }
  }
}

// The arrangement of both boundaries: nodes and, per segment, its split points.
struct Arrangement {
  std::vector<glm::dvec2> node_pos;
  std::map<std::pair<std::int64_t, std::int64_t>, int> vertex_node;
  std::vector<Segment> segs;        // polygon a's first, then b's
  std::size_t num_a = 0;
  std::vector<std::vector<Split>> splits;

  int VertexNode(IPoint p) {
    auto [it, inserted] = vertex_node.try_emplace({p.x, p.y}, int(node_pos.size()));
    if (inserted) node_pos.push_back(glm::dvec2(p));
    return it->second;
  }
  void SplitAtVertex(std::size_t s, IPoint v) {
    splits[s].push_back({ParamOf(segs[s].p, segs[s].q, v), VertexNode(v)});
  }
};

void Intersect(Arrangement& g, std::size_t i, std::size_t j) {
  const Segment &a = g.segs[i], &b = g.segs[j];
  if (std::max(a.p.x, a.q.x) < std::min(b.p.x, b.q.x) ||
      std::max(b.p.x, b.q.x) < std::min(a.p.x, a.q.x) ||
      std::max(a.p.y, a.q.y) < std::min(b.p.y, b.q.y) ||
      std::max(b.p.y, b.q.y) < std::min(a.p.y, a.q.y)) {
    return;
  }
  const I128 o1 = Orient(a.p, a.q, b.p), o2 = Orient(a.p, a.q, b.q);
  const I128 o3 = Orient(b.p, b.q, a.p), o4 = Orient(b.p, b.q, a.q);
  if (Sign(o1) * Sign(o2) < 0 && Sign(o3) * Sign(o4) < 0) {
    // Proper crossing: t_a = cross(b.p - a.p, db) / cross(da, db), t_b likewise.
    const IPoint da = a.q - a.p, db = b.q - b.p, ab = b.p - a.p;
    std::int64_t den = da.x * db.y - da.y * db.x;
    std::int64_t num_a = ab.x * db.y - ab.y * db.x, num_b = ab.x * da.y - ab.y * da.x;
    if (den < 0) den = -den, num_a = -num_a, num_b = -num_b;
    const int node = int(g.node_pos.size());
    const long double t = static_cast<long double>(num_a) / den;
    g.node_pos.push_back({static_cast<double>(a.p.x + t * da.x),
                          static_cast<double>(a.p.y + t * da.y)});
    g.splits[i].push_back({{num_a, den}, node});
    g.splits[j].push_back({{num_b, den}, node});
    return;
  }
  // Touching or collinear: split each segment at the other's endpoints inside it.
  if (o1 == 0 && StrictlyBetween(a.p, a.q, b.p)) g.SplitAtVertex(i, b.p);
  if (o2 == 0 && StrictlyBetween(a.p, a.q, b.q)) g.SplitAtVertex(i, b.q);
  if (o3 == 0 && StrictlyBetween(b.p, b.q, a.p)) g.SplitAtVertex(j, a.p);
  if (o4 == 0 && StrictlyBetween(b.p, b.q, a.q)) g.SplitAtVertex(j, a.q);
}

// A boundary piece between two nodes; seg[k] is the segment of polygon k carrying it.
struct Piece {
  int u = 0, v = 0;
  int seg[2] = {-1, -1};
};

std::vector<Piece> Pieces(Arrangement& g) {
  std::map<std::pair<int, int>, std::size_t> index;
  std::vector<Piece> pieces;
  for (std::size_t s = 0; s < g.segs.size(); ++s) {
    std::vector<Split>& sp = g.splits[s];
    sp.push_back({{0, 1}, g.VertexNode(g.segs[s].p)});
    sp.push_back({{1, 1}, g.VertexNode(g.segs[s].q)});
    std::sort(sp.begin(), sp.end(), [](const Split& x, const Split& y) { return x.t < y.t; });
    for (std::size_t k = 0; k + 1 < sp.size(); ++k) {
      const int u = sp[k].node, v = sp[k + 1].node;
      if (u == v) continue;  // the same vertex found twice
      auto [it, inserted] = index.try_emplace({std::min(u, v), std::max(u, v)}, pieces.size());
      if (inserted) pieces.push_back({u, v, {-1, -1}});
      pieces[it->second].seg[s < g.num_a ? 0 : 1] = int(s);
    }
  }
  return pieces;
}

// Inside states of polygon k on the left and right of a piece: the parity of boundary
// crossings along a ray from the midpoint (upwards for a mostly horizontal piece, to
// +x otherwise), ignoring the piece's own segment. The ray's side has that parity;
// when the piece lies on polygon k's boundary the other side has the opposite one.
std::pair<bool, bool> SideStates(const Arrangement& g, const Piece& piece, int k) {
  const glm::dvec2 pu = g.node_pos[piece.u], pv = g.node_pos[piece.v];
  const long double mx = (static_cast<long double>(pu.x) + pv.x) / 2;
  const long double my = (static_cast<long double>(pu.y) + pv.y) / 2;
  const double dx = pv.x - pu.x, dy = pv.y - pu.y;
  const bool up = std::abs(dx) >= std::abs(dy);
  const std::size_t begin = k == 0 ? 0 : g.num_a, end = k == 0 ? g.num_a : g.segs.size();
  bool parity = false;
  for (std::size_t s = begin; s < end; ++s) {
    if (int(s) == piece.seg[k]) continue;
    // In the ray's frame: c is the coordinate along the ray, h the one across it.
    const long double h1 = up ? g.segs[s].p.x : g.segs[s].p.y;
    const long double h2 = up ? g.segs[s].q.x : g.segs[s].q.y;
    const long double c1 = up ? g.segs[s].p.y : g.segs[s].p.x;
    const long double c2 = up ? g.segs[s].q.y : g.segs[s].q.x;
    const long double hm = up ? mx : my, cm = up ? my : mx;
    if ((h1 > hm) == (h2 > hm)) continue;
    // The crossing lies beyond the midpoint when c1 + (hm - h1)(c2 - c1)/(h2 - h1) > cm.
    const long double lhs = (c1 - cm) * (h2 - h1) + (hm - h1) * (c2 - c1);
    if ((h2 > h1) ? lhs > 0 : lhs < 0) parity = !parity;
  }
  // Which side of the piece (u -> v, left normal (-dy, dx)) the ray leaves on.
  const bool ray_on_left = up ? dx > 0 : dy < 0;
  const bool ray_side = parity;
  const bool other_side = piece.seg[k] >= 0 ? !parity : parity;
  return ray_on_left ? std::pair{ray_side, other_side} : std::pair{other_side, ray_side};
}

bool Apply(SetOperation op, bool in_a, bool in_b) {
  switch (op) {
    case SetOperation::kIntersection: return in_a && in_b;
    case SetOperation::kUnion: return in_a || in_b;
    case SetOperation::kDifference: return in_a && !in_b;
    case SetOperation::kXor: return in_a != in_b;
  }
  return false;
}

// Stitches directed edges (result on their left) into rings. At a node the next edge
// is the unused outgoing one first clockwise from the way back, which keeps rings that
// touch at a vertex apart; each edge is used once, so the walk always ends.
std::vector<Ring> Stitch(const std::vector<glm::dvec2>& pos,
                         const std::vector<std::pair<int, int>>& edges) {
  std::vector<std::vector<std::size_t>> out(pos.size());
  for (std::size_t e = 0; e < edges.size(); ++e) out[edges[e].first].push_back(e);
  std::vector<bool> used(edges.size(), false);
  auto angle = [&](int from, int to) {
    return std::atan2(pos[to].y - pos[from].y, pos[to].x - pos[from].x);
  };
  std::vector<Ring> rings;
  for (std::size_t start = 0; start < edges.size(); ++start) {
    if (used[start]) continue;
    Ring ring;
    std::size_t e = start;
    while (true) {
      used[e] = true;
      ring.push_back(pos[edges[e].first]);
      const int v = edges[e].second;
      const double back = angle(v, edges[e].first);
      std::size_t best = edges.size();
      double best_turn = 0.0;
      for (std::size_t f : out[v]) {
        if (used[f] && f != start) continue;  // the start edge closes the ring
        double turn = back - angle(v, edges[f].second);  // clockwise from the way back
        while (turn <= 0.0) turn += 2.0 * M_PI;
        if (best == edges.size() || turn < best_turn) best = f, best_turn = turn;
      }
      if (best == edges.size() || best == start) break;
      e = best;
    }
    if (ring.size() >= 3) rings.push_back(std::move(ring));
  }
  return rings;
}

}  // namespace

std::vector<Ring> ClipWeilerAtherton(const Polygon& a, const Polygon& b, SetOperation op,
                                     const char* where) {
  const std::string where_a = std::string(where) + " A", where_b = std::string(where) + " B";
  std::vector<Segment> seg_a = BoundarySegments(a, where_a);
  std::vector<Segment> seg_b = BoundarySegments(b, where_b);
  RejectSelfCrossings(seg_a, where_a);
  RejectSelfCrossings(seg_b, where_b);
  Arrangement g;
  g.num_a = seg_a.size();
  g.segs = std::move(seg_a);
  g.segs.insert(g.segs.end(), seg_b.begin(), seg_b.end());
  g.splits.resize(g.segs.size());
  for (std::size_t i = 0; i < g.num_a; ++i) {
    for (std::size_t j = g.num_a; j < g.segs.size(); ++j) Intersect(g, i, j);
  }
  std::vector<std::pair<int, int>> edges;
  for (const Piece& piece : Pieces(g)) {
    const auto [a_left, a_right] = SideStates(g, piece, 0);
    const auto [b_left, b_right] = SideStates(g, piece, 1);
    const bool left = Apply(op, a_left, b_left), right = Apply(op, a_right, b_right);
    if (left == right) continue;
    edges.push_back(left ? std::pair{piece.u, piece.v} : std::pair{piece.v, piece.u});
  }
  return Stitch(g.node_pos, edges);
}

}  // namespace tessera::geometry
