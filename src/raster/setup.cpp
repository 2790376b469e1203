// Primitive setup: turns each triangle of the index buffer into zero or more
// RasterTriangles (fan pieces of its clipped polygon) in submission order, and
// counts each input triangle once by its fate. The sample loop (tile.cpp)
// consumes them; nothing here touches the visibility buffer.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>

#include "raster/detail/setup.h"

namespace tessera::raster::detail {

namespace {

// A piece's fates in order of precedence: a triangle cut into several pieces
// takes the highest fate of its pieces (rasterized if any piece reaches the
// sample loop).
enum class Fate { kNone = -1, kZeroArea = 0, kSmall = 1, kBackface = 2, kRasterized = 3 };

// A clip-space vertex after the perspective divide and the viewport.
struct ScreenVertex {
  FixedPoint fixed;      // snapped
  glm::dvec3 unsnapped;  // (x_s, y_s, window depth d = z / w)
  double inv_w = 0.0;
  glm::dvec3 bary{0.0};
};

// The divide and viewport of one clip-space vertex: the only place either
// is computed, so cached and per-piece screen positions are the same bits.
ScreenPosition Project(const SetupContext& context, const glm::dvec4& p) {
  const glm::dvec2 s = scene::ClipToScreen(p.x, p.y, p.w, context.width, context.height);
  ScreenPosition out;
  out.fixed = {SnapToFixed(s.x, context.subpixel_bits), SnapToFixed(s.y, context.subpixel_bits)};
  out.x = s.x;
  out.y = s.y;
  out.d = p.z / p.w;
  out.inv_w = 1.0 / p.w;
  return out;
}

ScreenVertex FromPosition(const ScreenPosition& p, const glm::dvec3& bary) {
  ScreenVertex out;
  out.fixed = p.fixed;
  out.unsnapped = glm::dvec3(p.x, p.y, p.d);
  out.inv_w = p.inv_w;
  out.bary = bary;
  return out;
}

ScreenVertex ToScreen(const SetupContext& context, const geometry::ClipVertex& v) {
  return FromPosition(Project(context, v.position), v.bary);
}

glm::dvec3 UnitBary(int k) {
  glm::dvec3 bary(0.0);
  bary[k] = 1.0;
  return bary;
}

// Where corner k of triangle t lives in the arrays setup reads.
struct VertexView {
  const ClipSpaceVertices* clip = nullptr;
  bool projected = false;  // false: project per corner
  CornerArrays screen;
  const std::uint32_t* outcode = nullptr;
  std::size_t num_vertices = 0;  // of the mesh, for the range check
  std::size_t base = 0, begin = 0;
  bool per_corner = false;

  std::size_t Slot(std::size_t t, int k, std::uint32_t id) const {
    return per_corner ? 3 * (t - begin) + static_cast<std::size_t>(k) : id - base;
  }
};

// The smallest and largest vertex id triangles [begin, end) use, and the
// window that spans them (0 if none is in range). Ids out of range are left
// out (the triangle loop reports them).
std::size_t IndexSpan(const SetupContext& context, const scene::Mesh& mesh, std::size_t begin,
                      std::size_t end, std::uint32_t& lo, std::uint32_t& hi) {
  IndexRange(context.target, mesh.indices.data() + 3 * begin, 3 * (end - begin),
             mesh.num_vertices(), lo, hi);
  return lo <= hi ? std::size_t{hi} - lo + 1 : 0;
}

// Transforms the vertices of the source's triangles into the window (see
// VertexWindow) and projects those that need no clipping.
VertexView PrepareWindow(const SetupContext& context, const SetupSource& source,
                         VertexWindow& window) {
  const scene::Mesh& mesh = *source.mesh;
  const std::size_t num_vertices = mesh.num_vertices();
  const std::uint32_t* ids = mesh.indices.data() + 3 * source.begin;
  const std::size_t corners = 3 * (source.end - source.begin);
  std::uint32_t lo = 0, hi = 0;
  const std::size_t span = IndexSpan(context, mesh, source.begin, source.end, lo, hi);
  window.per_corner = span > kWindowSlotsPerCorner * corners;
  window.base = lo <= hi ? lo : 0;
  const std::size_t slots = window.per_corner ? corners : span;
  ResizeClipSpaceVertices(slots, window.clip);
  // Only the scalar code reads which slots are used: a SIMD target
  // transforms and projects every slot.
  window.used.clear();
  if (context.target == 0) {
    window.used.assign(slots, 0);
    for (std::size_t j = 0; j < corners; ++j) {
      if (ids[j] < num_vertices) window.used[window.per_corner ? j : ids[j] - window.base] = 1;
    }
  }
  if (window.per_corner) {
    TransformVertexList(context.target, mesh, *source.mvp, context.planes, ids, corners,
                        window.clip);
  } else {
    TransformVertexWindow(context.target, mesh, *source.mvp, context.planes, window.base, span,
                          window.used.data(), window.clip);
  }
  const ClipSpaceVertices& c = window.clip;
  if (context.target != 0) {  // the SIMD kernel projects every slot, the same bits
    ProjectVerticesSimd(context.target, {context.width, context.height, context.subpixel_bits}, c,
                        window.screen);
  } else {
    window.screen.Resize(slots);
    for (std::size_t j = 0; j < slots; ++j) {
      if (!window.used[j] || (c.outcode[j] & kOutNeedsClip)) continue;  // never read
      window.screen.Set(j, Project(context, c.Position(j)));
    }
  }
  VertexView view;
  view.clip = &window.clip;
  view.projected = true;
  view.screen = window.screen;
  view.outcode = window.clip.outcode.data();
  view.num_vertices = num_vertices;
  view.base = window.base;
  view.begin = source.begin;
  view.per_corner = window.per_corner;
  return view;
}

}  // namespace

bool WindowIsPerCorner(const SetupContext& context, const scene::Mesh& mesh, std::size_t begin,
                       std::size_t end) {
  std::uint32_t lo = 0, hi = 0;
  return IndexSpan(context, mesh, begin, end, lo, hi) > kWindowSlotsPerCorner * 3 * (end - begin);
}

void MeshVertexRange(const SetupContext& context, const scene::Mesh& mesh, const glm::dmat4& mvp,
                     std::size_t begin, std::size_t end, MeshVertices& out) {
  TransformVertexRange(context.target, mesh, mvp, context.planes, begin, end, out.clip);
  const ClipSpaceVertices& c = out.clip;
  if (context.target != 0) {
    ProjectVertexRecordsSimd(context.target, {context.width, context.height, context.subpixel_bits},
                             c, begin, end, out.records.data());
    return;
  }
  for (std::size_t j = begin; j < end; ++j) {
    if (c.outcode[j] & kOutNeedsClip) continue;  // never read
    ScreenRecord& r = out.records[j];
    const ScreenPosition p = Project(context, c.Position(j));
    r.x = p.x, r.y = p.y, r.d = p.d;
    r.fx = static_cast<std::int32_t>(p.fixed.x), r.fy = static_cast<std::int32_t>(p.fixed.y);
  }
}

namespace {

// ceil(v / 2^bits) for any sign (>> is an arithmetic, flooring shift).
std::int64_t CeilShift(std::int64_t v, int bits) { return -((-v) >> bits); }

Fate SetupPiece(const SetupContext& context, std::array<ScreenVertex, 3> v, std::uint32_t prim,
                std::vector<RasterTriangle>& out) {
  std::int64_t area2 = TwiceSignedArea(v[0].fixed, v[1].fixed, v[2].fixed);
  if (area2 == 0) return Fate::kZeroArea;
  // area2 > 0 is clockwise in NDC (see TwiceSignedArea).
  const bool front = (context.front_face == FrontFace::kCcw) == (area2 < 0);
  if ((context.cull & kCullBackface) && !front) return Fate::kBackface;
  if (area2 < 0) {
    // Reorder to positive winding, so that "inside" is E >= 0 on all edges;
    // each vertex keeps its attributes.
    std::swap(v[1], v[2]);
    area2 = -area2;
  }
  const FixedPoint lo{std::min({v[0].fixed.x, v[1].fixed.x, v[2].fixed.x}),
                      std::min({v[0].fixed.y, v[1].fixed.y, v[2].fixed.y})};
  const FixedPoint hi{std::max({v[0].fixed.x, v[1].fixed.x, v[2].fixed.x}),
                      std::max({v[0].fixed.y, v[1].fixed.y, v[2].fixed.y})};
  if ((context.cull & kCullSmall) && !BoxContainsSample(context, lo, hi)) return Fate::kSmall;

  const int bits = context.subpixel_bits;
  // Built in place (a RasterTriangle is ~280 bytes); removed again if its
  // depth plane turns out degenerate.
  RasterTriangle& t = out.emplace_back();
  t.edges = MakeTriangleEdges({v[0].fixed, v[1].fixed, v[2].fixed});
  // A sample (px << bits) + o with o in [0, 2^bits) can lie in [lo, hi] only
  // for px in [lo >> bits, hi >> bits]; clamped, the box may become empty.
  t.px_min = static_cast<int>(std::max<std::int64_t>(0, lo.x >> bits));
  t.px_max = static_cast<int>(std::min<std::int64_t>(context.width - 1, hi.x >> bits));
  t.py_min = static_cast<int>(std::max<std::int64_t>(0, lo.y >> bits));
  t.py_max = static_cast<int>(std::min<std::int64_t>(context.height - 1, hi.y >> bits));
  // Depth from the unsnapped positions (the true surface); if those are
  // collinear, from the snapped ones, which have non-zero area.
  if (!MakeDepthPlane({v[0].unsnapped, v[1].unsnapped, v[2].unsnapped}, t.depth)) {
    std::array<glm::dvec3, 3> snapped;
    for (int k = 0; k < 3; ++k) {
      snapped[k] = glm::dvec3(std::ldexp(static_cast<double>(v[k].fixed.x), -bits),
                              std::ldexp(static_cast<double>(v[k].fixed.y), -bits),
                              v[k].unsnapped.z);
    }
    if (!MakeDepthPlane(snapped, t.depth)) {
      out.pop_back();
      return Fate::kZeroArea;
    }
  }
  for (int k = 0; k < 3; ++k) {
    t.inv_w[k] = v[k].inv_w;
    t.bary[k] = v[k].bary;
  }
  t.prim = prim;
  t.front = front;
  if (context.fast_depth) SetFastDepth(t, bits);
  return Fate::kRasterized;
}

// Clips batch.polygon against the near/far planes the outcodes ask for, then
// against the guard-band planes that any remaining vertex is outside of.
// Returns false when nothing with area remains.
bool ClipTriangle(const SetupContext& context, std::uint16_t any_out, SetupBatch& batch) {
  std::array<geometry::ClipPlane, kNumFramePlanes> planes;
  std::size_t n = 0;
  if (any_out & kOutNear) planes[n++] = context.planes.planes[kPlaneNear];
  if (any_out & kOutFar) planes[n++] = context.planes.planes[kPlaneFar];
  if (!geometry::ClipPolygon(batch.polygon, std::span(planes.data(), n), batch.scratch)) {
    return false;
  }
  // Vertices made by the near/far clip need their guard bits; the original
  // ones recompute to the bits the vertex stage found.
  std::uint16_t guard = 0;
  for (const geometry::ClipVertex& v : batch.polygon) {
    guard |= ComputeOutcode(context.planes, v.position) & kOutGuardMask;
  }
  n = 0;
  for (int i = kFirstGuardPlane; i < kNumFramePlanes; ++i) {
    if (guard & (1u << i)) planes[n++] = context.planes.planes[i];
  }
  return geometry::ClipPolygon(batch.polygon, std::span(planes.data(), n), batch.scratch);
}

void CountFate(Fate fate, SetupCounts& counts) {
  switch (fate) {
    case Fate::kNone: ++counts.frustum; break;
    case Fate::kZeroArea: ++counts.zero_area; break;
    case Fate::kSmall: ++counts.small; break;
    case Fate::kBackface: ++counts.backface; break;
    case Fate::kRasterized: ++counts.rasterized; break;
  }
}

}  // namespace

bool MakeDepthPlane(const std::array<glm::dvec3, 3>& p, DepthPlane& plane) {
  const glm::dvec3 u = p[1] - p[0];
  const glm::dvec3 v = p[2] - p[0];
  // Normal u × v of the plane; d = d0 - (nx (x - x0) + ny (y - y0)) / nz.
  const double nz = u.x * v.y - u.y * v.x;
  if (nz == 0.0) return false;
  const double nx = u.y * v.z - u.z * v.y;
  const double ny = u.z * v.x - u.x * v.z;
  const double ddx = -nx / nz;
  const double ddy = -ny / nz;
  if (!std::isfinite(ddx) || !std::isfinite(ddy)) return false;
  plane = DepthPlane{p[0].x, p[0].y, p[0].z, ddx, ddy};
  return true;
}

void SetFastDepth(RasterTriangle& t, int subpixel_bits) {
  // Edge k runs from vertex k+1 to vertex k+2 (MakeTriangleEdges).
  const Edge* from_vertex[3] = {&t.edges[2], &t.edges[0], &t.edges[1]};
  double z[3];
  for (int k = 0; k < 3; ++k) {
    z[k] = t.depth.Evaluate(FixedToPixels(from_vertex[k]->x0, subpixel_bits),
                            FixedToPixels(from_vertex[k]->y0, subpixel_bits));
  }
  FastDepth& f = t.fast;
  f.z0 = static_cast<float>(z[0]);
  f.dz1 = static_cast<float>(z[1]) - f.z0;
  f.dz2 = static_cast<float>(z[2]) - f.z0;
  // e0 at v0 is the doubled area (an integer below 2^62).
  const std::int64_t area2 =
      EvaluateEdge(t.edges[0], from_vertex[0]->x0, from_vertex[0]->y0);
  f.twice_area = static_cast<float>(static_cast<double>(area2));
  // Terms below 2^100 keep every product and sum of a sample finite.
  constexpr float kLargest = 0x1p100f;
  f.finite =
      std::fabs(f.z0) < kLargest && std::fabs(f.dz1) < kLargest && std::fabs(f.dz2) < kLargest;
}

CompactTriangle MakeCompact(const RasterTriangle& t) {
  // Edge k runs from vertex k+1 to vertex k+2 (MakeTriangleEdges).
  const Edge* from_vertex[3] = {&t.edges[2], &t.edges[0], &t.edges[1]};
  CompactTriangle c;
  for (int k = 0; k < 3; ++k) {
    c.x[k] = static_cast<std::int32_t>(from_vertex[k]->x0);
    c.y[k] = static_cast<std::int32_t>(from_vertex[k]->y0);
  }
  c.prim = t.prim;
  c.z0 = t.fast.z0;
  c.dz1 = t.fast.dz1;
  c.dz2 = t.fast.dz2;
  c.twice_area = t.fast.twice_area;
  c.px_min = static_cast<std::uint16_t>(t.px_min);
  c.px_max = static_cast<std::uint16_t>(t.px_max);
  c.py_min = static_cast<std::uint16_t>(t.py_min);
  c.py_max = static_cast<std::uint16_t>(t.py_max);
  return c;
}

void AddCompact(const CompactTriangle& c, int bits, SetupBatch& batch) {
  if (FitsSmallRecord(c, bits)) {
    FillSmallRecord(c, bits, batch.small.emplace_back());
    return;
  }
  SmallRecord& stub = batch.small.emplace_back();
  stub.x[0] = kWideRecord;
  stub.prim = static_cast<std::uint32_t>(batch.compact.size());
  batch.compact.push_back(c);
}

void CompactRecords(const SetupContext& context, std::size_t first, SetupBatch& batch) {
  if (!context.compact) return;
  std::vector<RasterTriangle>& full = batch.triangles;
  std::size_t kept = first;
  for (std::size_t i = first; i < full.size(); ++i) {
    const RasterTriangle& t = full[i];
    if (t.px_min > t.px_max || t.py_min > t.py_max) continue;
    CompactTriangle c = MakeCompact(t);
    if (!t.fast.finite) {
      if (kept != i) full[kept] = t;
      c.full = static_cast<std::uint32_t>(kept++);
    }
    AddCompact(c, context.subpixel_bits, batch);
  }
  full.resize(kept);
}

bool BoxContainsSample(const SetupContext& context, const FixedPoint& lo, const FixedPoint& hi) {
  const int bits = context.subpixel_bits;
  for (std::size_t s = 0; s < context.sample_x.size(); ++s) {
    // Pixels px with lo <= (px << bits) + offset <= hi, clamped to the viewport.
    const std::int64_t ox = context.sample_x[s];
    const std::int64_t oy = context.sample_y[s];
    const std::int64_t x_first = std::max<std::int64_t>(0, CeilShift(lo.x - ox, bits));
    const std::int64_t x_last = std::min<std::int64_t>(context.width - 1, (hi.x - ox) >> bits);
    const std::int64_t y_first = std::max<std::int64_t>(0, CeilShift(lo.y - oy, bits));
    const std::int64_t y_last = std::min<std::int64_t>(context.height - 1, (hi.y - oy) >> bits);
    if (x_first <= x_last && y_first <= y_last) return true;
  }
  return false;
}

void SetupUnclipped(const SetupContext& context, const CornerArrays& screen,
                    const std::array<std::uint32_t, 3>& slot, std::uint32_t prim,
                    SetupBatch& batch) {
  std::array<ScreenVertex, 3> v;
  for (int k = 0; k < 3; ++k) v[k] = FromPosition(screen.At(slot[k]), UnitBary(k));
  const std::size_t first = batch.triangles.size();
  CountFate(SetupPiece(context, v, prim, batch.triangles), batch.counts);
  CompactRecords(context, first, batch);
}

void SetupTriangles(const SetupContext& context, const SetupSource& source, SetupBatch& batch) {
  const std::vector<std::uint32_t>& indices = source.mesh->indices;
  VertexView view;
  if (source.vertices) {
    view.clip = source.vertices;
    view.num_vertices = source.vertices->x.size();
    view.outcode = source.vertices->outcode.data();
    if (source.records) {
      view.projected = true;
      view.screen = CornerArrays(source.records);
    }
  } else {
    const auto start = std::chrono::steady_clock::now();
    view = PrepareWindow(context, source, batch.window);
    batch.vertex_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
            .count();
  }
  const ClipSpaceVertices& vertices = *view.clip;
  // Packet setup needs the cached screen positions (and slots that fit the
  // packet's 32-bit entries); it is chosen once per batch.
  const PacketSetup packet_setup =
      context.target != 0 && view.projected &&
              view.num_vertices <= std::numeric_limits<std::uint32_t>::max()
          ? PacketSetupFor(context.target)
          : nullptr;
  TrianglePacket packet;
  const auto flush = [&] {
    if (packet.size > 0) packet_setup(context, view.screen, packet, batch);
  };
  const PacketCollect collect = packet_setup ? PacketCollectFor(context.target) : nullptr;
  PacketSource packet_source;
  if (collect) {
    packet_source = PacketSource{indices.data(), view.num_vertices, view.outcode,   view.screen,
                                 view.base,      view.begin,        view.per_corner};
  }
  for (std::size_t t = source.begin; t < source.end; ++t) {
    // Runs of triangles that need no clipping go through packet collection;
    // the loop below takes the triangle it stops at, and the short tail.
    if (collect && (t = collect(context, packet_source, t, source.end, packet, batch)) == source.end) {
      break;
    }
    std::array<std::uint32_t, 3> id{indices[3 * t], indices[3 * t + 1], indices[3 * t + 2]};
    std::array<std::size_t, 3> slot{};
    std::uint16_t all_out = 0xFFFF;
    std::uint16_t any_out = 0;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t i = id[k];
      if (i >= view.num_vertices) {
        Fail(*source.where, "triangle " + std::to_string(t) + " uses vertex " + std::to_string(i) +
                                " but the mesh has " + std::to_string(view.num_vertices) +
                                " vertices");
      }
      slot[k] = view.Slot(t, k, i);
      const std::uint16_t code = vertices.outcode[slot[k]];
      if (code & kOutNonFinite) {
        Fail(*source.where, "triangle " + std::to_string(t) + " uses vertex " + std::to_string(i) +
                                " whose clip-space position is not finite (NaN/Inf position "
                                "or model matrix)");
      }
      all_out &= code;
      any_out |= code;
    }
    if ((context.cull & kCullFrustum) && (all_out & kOutFrustumMask)) {
      ++batch.counts.frustum;
      continue;
    }
    if (!(any_out & kOutNeedsClip) && packet_setup) {
      // Unclipped, set up with the packet's other triangles; the packet is
      // flushed before any later record is appended, keeping the order.
      for (int k = 0; k < 3; ++k) {
        packet.slot[k][packet.size] = static_cast<std::uint32_t>(slot[k]);
      }
      packet.prim[packet.size++] = static_cast<std::uint32_t>(t);
      if (packet.size == kPacketTriangles) flush();
      continue;
    }
    if (!(any_out & kOutNeedsClip)) {
      // Unclipped: the polygon would be the triangle itself, one fan piece.
      std::array<ScreenVertex, 3> v;
      for (int k = 0; k < 3; ++k) {
        v[k] = view.projected ? FromPosition(view.screen.At(slot[k]), UnitBary(k))
                              : ToScreen(context, {vertices.Position(slot[k]), UnitBary(k)});
      }
      const std::size_t first = batch.triangles.size();
      CountFate(SetupPiece(context, v, static_cast<std::uint32_t>(t), batch.triangles),
                batch.counts);
      CompactRecords(context, first, batch);
      continue;
    }
    if (packet_setup) flush();
    batch.polygon.clear();
    for (int k = 0; k < 3; ++k) batch.polygon.push_back({vertices.Position(slot[k]), UnitBary(k)});
    ++batch.counts.clipped;
    if (!ClipTriangle(context, any_out, batch)) {
      CountFate(Fate::kNone, batch.counts);  // nothing inside the frustum
      continue;
    }
    // Fan triangulation of the (convex) clipped polygon; every piece keeps
    // the original triangle's prim id and carries barycentrics.
    Fate fate = Fate::kNone;
    const std::size_t first_record = batch.triangles.size();
    const std::size_t n = batch.polygon.size();
    const ScreenVertex first = ToScreen(context, batch.polygon[0]);
    ScreenVertex prev = ToScreen(context, batch.polygon[1]);
    for (std::size_t k = 2; k < n; ++k) {
      const ScreenVertex cur = ToScreen(context, batch.polygon[k]);
      const Fate piece = SetupPiece(context, {first, prev, cur}, static_cast<std::uint32_t>(t),
                                    batch.triangles);
      fate = std::max(fate, piece);
      prev = cur;
    }
    CompactRecords(context, first_record, batch);
    CountFate(fate, batch.counts);
  }
  if (packet_setup) flush();
}

}  // namespace tessera::raster::detail
