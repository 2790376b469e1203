// Packet setup: the unclipped triangles of a batch set up N per vector
// (int64 and double lanes, Highway, compiled for every x86 target). Each
// lane does what SetupPiece does for one triangle, with the same integer
// arithmetic (exact: every product of fixed-point differences is below 2^62,
// fixed.h) and the same double operations in the same order (Mul/Sub/Div,
// never MulAdd), so every record equals the scalar one bit for bit. Records
// are written lane by lane in submission order; a lane whose depth plane
// needs the snapped positions takes the scalar code (SetupUnclipped).
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "raster/setup_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "raster/detail/fixed.h"
#include "raster/detail/prefetch.h"
#include "raster/detail/setup.h"
#include "raster/detail/simd.h"

HWY_BEFORE_NAMESPACE();
namespace tessera::raster::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using DI = hn::ScalableTag<std::int64_t>;
using DD = hn::Rebind<double, DI>;
using DF = hn::Rebind<float, DI>;
using DU32 = hn::Rebind<std::uint32_t, DI>;  // packet slots, a lane per int64 lane
using VI = hn::Vec<DI>;
using VD = hn::Vec<DD>;
using MI = hn::Mask<DI>;

// Widest int64 vector of any target (AVX-512); the lane arrays below hold
// one vector of the target that runs.
constexpr int kMaxLanes = 8;
static_assert(kPacketTriangles % kMaxLanes == 0, "packets are whole vectors on every target");
// How far ahead packet collection prefetches the vertex pass's records.
constexpr std::size_t kPrefetchTriangles = 128;

// What a lane produced, stored from the vectors for the records.
enum LaneFate : std::int64_t {
  kLaneRasterized = 0,
  kLaneZeroArea = 1,
  kLaneBackface = 2,
  kLaneSmall = 3,
  kLaneScalar = 4,  // depth plane from the unsnapped positions failed
};
struct Lanes {
  alignas(64) std::int64_t fate[kMaxLanes], swapped[kMaxLanes], front[kMaxLanes];
  alignas(64) std::int64_t x0[3][kMaxLanes], y0[3][kMaxLanes], dx[3][kMaxLanes], dy[3][kMaxLanes],
      bias[3][kMaxLanes];
  alignas(64) std::int64_t px_min[kMaxLanes], px_max[kMaxLanes], py_min[kMaxLanes],
      py_max[kMaxLanes];
  alignas(64) double x[kMaxLanes], y[kMaxLanes], d[kMaxLanes], ddx[kMaxLanes], ddy[kMaxLanes];
  alignas(64) double inv_w[3][kMaxLanes];
  // The fast contract's terms (SetFastDepth), when the context asks for them.
  alignas(64) float z0[kMaxLanes], dz1[kMaxLanes], dz2[kMaxLanes], twice_area[kMaxLanes];
  alignas(64) std::int64_t finite[kMaxLanes];
};

// Corner k of packet entries [first, first + n) in the lanes, gathered from
// the screen arrays (a window's or the vertex pass's); lanes [n, lanes) repeat entry first + n - 1,
// so that they compute something harmless (their results are never read). 1/w only when the records
// keep it (not compact ones).
struct CornerLanes {
  VI fx[3], fy[3];
  VD x[3], y[3], d[3], inv_w[3];
};

// The kernels below come in two layouts of the corners' screen positions,
// chosen once per packet: a window's SoA arrays (kRecords false) or the
// vertex pass's records (true; CornerArrays). Slot indices are scaled by
// the layout's shift before any gather.
template <bool kRecords>
HWY_INLINE VI ScaleSlots(VI slot) {
  if constexpr (kRecords) return hn::ShiftLeft<kScreenRecordShift>(slot);
  return slot;
}

// The snapped position of the corners at `index` (slots already scaled),
// from a window's arrays or a record's 8-byte pair (x low, y high).
template <bool kRecords>
HWY_INLINE void SnappedCorner(const CornerArrays& screen, VI index, VI& fx, VI& fy) {
  const DI di;
  if constexpr (!kRecords) {
    fx = hn::GatherIndex(di, screen.fx, index);
    fy = hn::GatherIndex(di, screen.fy, index);
    return;
  }
  const VI pair = hn::GatherIndex(di, screen.fxy, index);
  fx = hn::ShiftRight<32>(hn::ShiftLeft<32>(pair));  // arithmetic: the sign of x
  fy = hn::ShiftRight<32>(pair);
}

template <bool kRecords>
CornerLanes GatherCorners(const SetupContext& context, const CornerArrays& screen,
                          const TrianglePacket& packet, int first, int n) {
  const DI di;
  const DD dd;
  const hn::Rebind<std::uint32_t, DI> du;
  const hn::Rebind<std::uint64_t, DI> du64;
  const auto valid = hn::FirstN(di, static_cast<std::size_t>(n));
  CornerLanes c;
  for (int k = 0; k < 3; ++k) {
    // The packet's arrays hold a whole vector past any entry `first` starts.
    const VI loaded = hn::BitCast(di, hn::PromoteTo(du64, hn::LoadU(du, &packet.slot[k][first])));
    const VI slot = ScaleSlots<kRecords>(
        hn::IfThenElse(valid, loaded, hn::Set(di, packet.slot[k][first + n - 1])));
    c.x[k] = hn::GatherIndex(dd, screen.x, slot);
    c.y[k] = hn::GatherIndex(dd, screen.y, slot);
    c.d[k] = hn::GatherIndex(dd, screen.d, slot);
    SnappedCorner<kRecords>(screen, slot, c.fx[k], c.fy[k]);
    c.inv_w[k] =
        context.compact || kRecords ? hn::Zero(dd) : hn::GatherIndex(dd, screen.inv_w, slot);
  }
  return c;
}

// ceil(v / 2^bits), as CeilShift in setup.cpp: -((-v) >> bits).
VI CeilShiftV(VI v, int bits) { return hn::Neg(hn::ShiftRightSame(hn::Neg(v), bits)); }

// a <= b for int64 lanes (Highway 1.0.3 has Gt but no Ge for them).
MI LessEq(VI a, VI b) { return hn::Not(hn::Gt(a, b)); }

// BoxContainsSample of setup.cpp per lane: some sample s has a pixel px
// with lo <= (px << bits) + offset <= hi on both axes, inside the viewport.
MI BoxContainsSampleV(const SetupContext& context, VI lo_x, VI lo_y, VI hi_x, VI hi_y) {
  const DI di;
  const int bits = context.subpixel_bits;
  const VI zero = hn::Zero(di);
  const VI x_max = hn::Set(di, context.width - 1);
  const VI y_max = hn::Set(di, context.height - 1);
  MI any = hn::FirstN(di, 0);
  for (std::size_t s = 0; s < context.sample_x.size(); ++s) {
    const VI ox = hn::Set(di, context.sample_x[s]);
    const VI oy = hn::Set(di, context.sample_y[s]);
    const VI x_first = hn::Max(zero, CeilShiftV(hn::Sub(lo_x, ox), bits));
    const VI x_last = hn::Min(x_max, hn::ShiftRightSame(hn::Sub(hi_x, ox), bits));
    const VI y_first = hn::Max(zero, CeilShiftV(hn::Sub(lo_y, oy), bits));
    const VI y_last = hn::Min(y_max, hn::ShiftRightSame(hn::Sub(hi_y, oy), bits));
    any = hn::Or(any, hn::And(LessEq(x_first, x_last), LessEq(y_first, y_last)));
  }
  return any;
}

// MakeEdge(from, to) of fixed.h per lane, stored as edge e of the lanes.
void StoreEdge(VI from_x, VI from_y, VI to_x, VI to_y, int e, Lanes& out) {
  const DI di;
  const VI dx = hn::Sub(to_x, from_x);
  const VI dy = hn::Sub(to_y, from_y);
  const VI zero = hn::Zero(di);
  // IsTopLeft: dy < 0 || (dy == 0 && dx > 0); bias 0 there, else -1.
  const MI top_left = hn::Or(hn::Lt(dy, zero), hn::And(hn::Eq(dy, zero), hn::Gt(dx, zero)));
  hn::Store(from_x, di, out.x0[e]);
  hn::Store(from_y, di, out.y0[e]);
  hn::Store(dx, di, out.dx[e]);
  hn::Store(dy, di, out.dy[e]);
  hn::Store(hn::IfThenZeroElse(top_left, hn::Set(di, -1)), di, out.bias[e]);
}

// SetFastDepth of setup.cpp per lane, operation by operation: the plane
// (anchored at corner 0, gradient ddx, ddy) at the snapped corners in double,
// rounded to fp32; the doubled area (`area2`, positive) to fp32 through
// double; the finiteness test in the same order of operations.
void StoreFastDepth(const SetupContext& context, const VI fx[3], const VI fy[3], const VD plane[5],
                    VI area2, Lanes& out) {
  const DD dd;
  const DF df;
  const VD unit = hn::Set(dd, 1.0 / FixedScale(context.subpixel_bits));
  const VD x0 = plane[0], y0 = plane[1], d0 = plane[2], ddx = plane[3], ddy = plane[4];
  VD z[3];
  for (int k = 0; k < 3; ++k) {
    const VD tx = hn::Mul(hn::Sub(hn::Mul(hn::ConvertTo(dd, fx[k]), unit), x0), ddx);
    const VD ty = hn::Mul(hn::Sub(hn::Mul(hn::ConvertTo(dd, fy[k]), unit), y0), ddy);
    z[k] = hn::Add(d0, hn::Add(tx, ty));
  }
  const auto z0 = hn::DemoteTo(df, z[0]);
  const auto dz1 = hn::Sub(hn::DemoteTo(df, z[1]), z0);
  const auto dz2 = hn::Sub(hn::DemoteTo(df, z[2]), z0);
  // Compared in double: the promotion is exact, so the test is the float one.
  const VD largest = hn::Set(dd, 0x1p100);
  const auto small_term = [&](hn::Vec<DF> v) {
    return hn::Lt(hn::Abs(hn::PromoteTo(dd, v)), largest);
  };
  const hn::Mask<DD> finite = hn::And(small_term(z0), hn::And(small_term(dz1), small_term(dz2)));
  hn::Store(z0, df, out.z0);
  hn::Store(dz1, df, out.dz1);
  hn::Store(dz2, df, out.dz2);
  hn::Store(hn::DemoteTo(df, hn::ConvertTo(dd, area2)), df, out.twice_area);
  hn::Store(hn::VecFromMask(DI(), hn::RebindMask(DI(), finite)), DI(), out.finite);
}

// SetupPiece's arithmetic for one vector of triangles; every lane's result
// goes to `out`, its fate decides which of them a record uses.
void SetupVector(const SetupContext& context, CornerLanes c, Lanes& out) {
  const DI di;
  const DD dd;
  const VI zero = hn::Zero(di);
  VI* fx = c.fx;
  VI* fy = c.fy;
  VD* x = c.x;
  VD* y = c.y;
  VD* d = c.d;
  VD* inv_w = c.inv_w;
  // TwiceSignedArea: exact in int64 (Highway's int64 Mul is the low 64 bits
  // of the product on every target, and the product fits).
  const VI area2 = hn::Sub(hn::Mul(hn::Sub(fx[1], fx[0]), hn::Sub(fy[2], fy[0])),
                           hn::Mul(hn::Sub(fy[1], fy[0]), hn::Sub(fx[2], fx[0])));
  const MI zero_area = hn::Eq(area2, zero);
  const MI negative = hn::Lt(area2, zero);
  const MI front = context.front_face == FrontFace::kCcw ? negative : hn::Not(negative);
  const MI backface = (context.cull & kCullBackface) ? hn::Not(front) : hn::FirstN(di, 0);
  // Positive winding: corners 1 and 2 trade places where the area is negative.
  const auto swap_i = [&](VI& a, VI& b) {
    const VI t = hn::IfThenElse(negative, b, a);
    b = hn::IfThenElse(negative, a, b);
    a = t;
  };
  const hn::Mask<DD> negative_d = hn::RebindMask(dd, negative);
  const auto swap_d = [&](VD& a, VD& b) {
    const VD t = hn::IfThenElse(negative_d, b, a);
    b = hn::IfThenElse(negative_d, a, b);
    a = t;
  };
  swap_i(fx[1], fx[2]);
  swap_i(fy[1], fy[2]);
  swap_d(x[1], x[2]);
  swap_d(y[1], y[2]);
  swap_d(d[1], d[2]);
  swap_d(inv_w[1], inv_w[2]);
  const VI lo_x = hn::Min(fx[0], hn::Min(fx[1], fx[2]));
  const VI lo_y = hn::Min(fy[0], hn::Min(fy[1], fy[2]));
  const VI hi_x = hn::Max(fx[0], hn::Max(fx[1], fx[2]));
  const VI hi_y = hn::Max(fy[0], hn::Max(fy[1], fy[2]));
  const MI small = (context.cull & kCullSmall)
                       ? hn::Not(BoxContainsSampleV(context, lo_x, lo_y, hi_x, hi_y))
                       : hn::FirstN(di, 0);
  // Edges k opposite vertex k (MakeTriangleEdges) and the pixel box; a
  // compact record keeps only the vertices (the edges' start points).
  if (context.compact) {
    for (int e = 0; e < 3; ++e) {
      hn::Store(fx[(e + 1) % 3], di, out.x0[e]);
      hn::Store(fy[(e + 1) % 3], di, out.y0[e]);
    }
  } else {
    StoreEdge(fx[1], fy[1], fx[2], fy[2], 0, out);
    StoreEdge(fx[2], fy[2], fx[0], fy[0], 1, out);
    StoreEdge(fx[0], fy[0], fx[1], fy[1], 2, out);
  }
  const int bits = context.subpixel_bits;
  hn::Store(hn::Max(zero, hn::ShiftRightSame(lo_x, bits)), di, out.px_min);
  hn::Store(hn::Min(hn::Set(di, context.width - 1), hn::ShiftRightSame(hi_x, bits)), di,
            out.px_max);
  hn::Store(hn::Max(zero, hn::ShiftRightSame(lo_y, bits)), di, out.py_min);
  hn::Store(hn::Min(hn::Set(di, context.height - 1), hn::ShiftRightSame(hi_y, bits)), di,
            out.py_max);
  // MakeDepthPlane through the unsnapped corners, its operations in order.
  const VD ux = hn::Sub(x[1], x[0]), uy = hn::Sub(y[1], y[0]), uz = hn::Sub(d[1], d[0]);
  const VD vx = hn::Sub(x[2], x[0]), vy = hn::Sub(y[2], y[0]), vz = hn::Sub(d[2], d[0]);
  const VD nz = hn::Sub(hn::Mul(ux, vy), hn::Mul(uy, vx));
  const VD nx = hn::Sub(hn::Mul(uy, vz), hn::Mul(uz, vy));
  const VD ny = hn::Sub(hn::Mul(uz, vx), hn::Mul(ux, vz));
  const VD ddx = hn::Div(hn::Neg(nx), nz);
  const VD ddy = hn::Div(hn::Neg(ny), nz);
  const hn::Mask<DD> plane_ok =
      hn::AndNot(hn::Eq(nz, hn::Zero(dd)), hn::And(hn::IsFinite(ddx), hn::IsFinite(ddy)));
  if (!context.compact) {  // a compact record keeps neither the plane nor 1/w
    hn::Store(x[0], dd, out.x);
    hn::Store(y[0], dd, out.y);
    hn::Store(d[0], dd, out.d);
    hn::Store(ddx, dd, out.ddx);
    hn::Store(ddy, dd, out.ddy);
    for (int k = 0; k < 3; ++k) hn::Store(inv_w[k], dd, out.inv_w[k]);
  }
  if (context.fast_depth) {
    const VD plane[5] = {x[0], y[0], d[0], ddx, ddy};
    StoreFastDepth(context, fx, fy, plane, hn::IfThenElse(negative, hn::Neg(area2), area2), out);
  }
  // Fates in SetupPiece's order of tests.
  VI fate = hn::IfThenElseZero(hn::Not(hn::RebindMask(di, plane_ok)), hn::Set(di, kLaneScalar));
  fate = hn::IfThenElse(small, hn::Set(di, kLaneSmall), fate);
  fate = hn::IfThenElse(backface, hn::Set(di, kLaneBackface), fate);
  fate = hn::IfThenElse(zero_area, hn::Set(di, kLaneZeroArea), fate);
  hn::Store(fate, di, out.fate);
  hn::Store(hn::VecFromMask(di, negative), di, out.swapped);
  hn::Store(hn::VecFromMask(di, front), di, out.front);
}

// The record of lane j, as SetupPiece builds it (emplace_back, then fields).
void AppendRecord(const Lanes& l, int j, std::uint32_t prim, const SetupContext& context,
                  std::vector<RasterTriangle>& out) {
  RasterTriangle& t = out.emplace_back();
  for (int e = 0; e < 3; ++e) {
    t.edges[e] = Edge{l.x0[e][j], l.y0[e][j], l.dx[e][j], l.dy[e][j], l.bias[e][j]};
  }
  t.px_min = static_cast<int>(l.px_min[j]);
  t.px_max = static_cast<int>(l.px_max[j]);
  t.py_min = static_cast<int>(l.py_min[j]);
  t.py_max = static_cast<int>(l.py_max[j]);
  t.depth = DepthPlane{l.x[j], l.y[j], l.d[j], l.ddx[j], l.ddy[j]};
  for (int k = 0; k < 3; ++k) t.inv_w[k] = l.inv_w[k][j];
  // Corner k carries the unit barycentric of the original corner it came from.
  const int second = l.swapped[j] ? 2 : 1;
  t.bary[0] = glm::dvec3(1.0, 0.0, 0.0);
  t.bary[1] = glm::dvec3(0.0);
  t.bary[1][second] = 1.0;
  t.bary[2] = glm::dvec3(0.0);
  t.bary[2][3 - second] = 1.0;
  t.prim = prim;
  t.front = l.front[j] != 0;
  if (context.fast_depth) {  // field by field: the record's padding stays zero, as SetFastDepth's
    t.fast.z0 = l.z0[j];
    t.fast.dz1 = l.dz1[j];
    t.fast.dz2 = l.dz2[j];
    t.fast.twice_area = l.twice_area[j];
    t.fast.finite = l.finite[j] != 0;
  }
}

// The compact record of lane j (CompactRecords of what AppendRecord would
// append), from the lanes; a box clamped away stores nothing. Lanes whose
// fast terms are not finite take the scalar code instead (compact lanes
// carry no 1/w for their full record).
void AppendCompact(const Lanes& l, int j, std::uint32_t prim, int bits, SetupBatch& batch) {
  if (l.px_min[j] > l.px_max[j] || l.py_min[j] > l.py_max[j]) return;
  // Vertex k is the start of edge k + 2 (MakeTriangleEdges).
  const std::int64_t x[3] = {l.x0[2][j], l.x0[0][j], l.x0[1][j]};
  const std::int64_t y[3] = {l.y0[2][j], l.y0[0][j], l.y0[1][j]};
  if (ExtentFitsSmallRecord(std::min({x[0], x[1], x[2]}), std::max({x[0], x[1], x[2]}),
                            std::min({y[0], y[1], y[2]}), std::max({y[0], y[1], y[2]}), bits)) {
    FillSmallRecord(x, y, static_cast<int>(l.px_min[j]), static_cast<int>(l.py_min[j]), bits, prim,
                    l.z0[j], l.dz1[j], l.dz2[j], batch.small.emplace_back());
    return;
  }
  CompactTriangle c;
  for (int k = 0; k < 3; ++k) {
    c.x[k] = static_cast<std::int32_t>(x[k]);
    c.y[k] = static_cast<std::int32_t>(y[k]);
  }
  c.prim = prim;
  c.z0 = l.z0[j];
  c.dz1 = l.dz1[j];
  c.dz2 = l.dz2[j];
  c.twice_area = l.twice_area[j];
  c.px_min = static_cast<std::uint16_t>(l.px_min[j]);
  c.px_max = static_cast<std::uint16_t>(l.px_max[j]);
  c.py_min = static_cast<std::uint16_t>(l.py_min[j]);
  c.py_max = static_cast<std::uint16_t>(l.py_max[j]);
  AddCompact(c, bits, batch);
}

template <bool kRecords>
void SetupPacketT(const SetupContext& context, const CornerArrays& screen, TrianglePacket& packet,
                  SetupBatch& batch) {
  const int lanes = static_cast<int>(hn::Lanes(DI()));
  Lanes out;
  for (int first = 0; first < packet.size; first += lanes) {
    const int n = std::min(lanes, packet.size - first);
    SetupVector(context, GatherCorners<kRecords>(context, screen, packet, first, n), out);
    for (int j = 0; j < n; ++j) {
      const std::uint32_t prim = packet.prim[first + j];
      const bool scalar = out.fate[j] == kLaneScalar ||
                          (out.fate[j] == kLaneRasterized && context.compact && !out.finite[j]);
      switch (scalar ? kLaneScalar : out.fate[j]) {
        case kLaneRasterized:
          if (context.compact) {
            AppendCompact(out, j, prim, context.subpixel_bits, batch);
          } else {
            AppendRecord(out, j, prim, context, batch.triangles);
          }
          ++batch.counts.rasterized;
          break;
        case kLaneZeroArea:
          ++batch.counts.zero_area;
          break;
        case kLaneBackface:
          ++batch.counts.backface;
          break;
        case kLaneSmall:
          ++batch.counts.small;
          break;
        default:
          SetupUnclipped(
              context, screen,
              {packet.slot[0][first + j], packet.slot[1][first + j], packet.slot[2][first + j]},
              prim, batch);
          break;
      }
    }
  }
  packet.size = 0;
}

void SetupPacketSimd(const SetupContext& context, const CornerArrays& screen,
                     TrianglePacket& packet, SetupBatch& batch) {
  if (screen.fxy) {
    SetupPacketT<true>(context, screen, packet, batch);
  } else {
    SetupPacketT<false>(context, screen, packet, batch);
  }
}

// SetupPiece's first two fates (zero area, then back-facing) of the lanes
// in `keep`, from their snapped corners alone: counted here, so that only
// the triangles left (most of a closed mesh's back half is culled) gather
// the rest of their corners and set up. Returns the lanes left.
template <bool kRecords>
hn::Mask<DU32> CullFacing(const SetupContext& context, const CornerArrays& screen,
                          const hn::Vec<DU32> slot[3], hn::Mask<DU32> keep, SetupBatch& batch) {
  const DI di;
  const DU32 du;
  const hn::Rebind<std::uint64_t, DI> du64;
  // Masks change lane type through their bits (the vectors differ in size).
  std::uint8_t bits[8] = {};
  hn::StoreMaskBits(du, keep, bits);
  const MI keep64 = hn::LoadMaskBits(di, bits);
  VI fx[3], fy[3];
  for (int k = 0; k < 3; ++k) {
    // Lanes not kept may read any slot of the window: all of them exist.
    const VI index = ScaleSlots<kRecords>(hn::BitCast(di, hn::PromoteTo(du64, slot[k])));
    SnappedCorner<kRecords>(screen, index, fx[k], fy[k]);
  }
  const VI area2 = hn::Sub(hn::Mul(hn::Sub(fx[1], fx[0]), hn::Sub(fy[2], fy[0])),
                           hn::Mul(hn::Sub(fy[1], fy[0]), hn::Sub(fx[2], fx[0])));
  const VI zero = hn::Zero(di);
  const MI zero_area = hn::And(keep64, hn::Eq(area2, zero));
  const MI negative = hn::Lt(area2, zero);
  const MI front = context.front_face == FrontFace::kCcw ? negative : hn::Not(negative);
  const MI backface = hn::AndNot(zero_area, hn::AndNot(front, keep64));
  batch.counts.zero_area += static_cast<std::int64_t>(hn::CountTrue(di, zero_area));
  batch.counts.backface += static_cast<std::int64_t>(hn::CountTrue(di, backface));
  hn::StoreMaskBits(di, hn::AndNot(hn::Or(zero_area, backface), keep64), bits);
  return hn::LoadMaskBits(du, bits);
}

// SetupTriangles' loop per vector of triangles (PacketCollect in setup.h):
// ids deinterleaved, slots, outcodes gathered; a lane the loop must take
// itself ends the run there, after the lanes before it are counted or
// packed in order.
template <bool kRecords>
std::size_t CollectPacketT(const SetupContext& context, const PacketSource& source, std::size_t t,
                           std::size_t end, TrianglePacket& packet, SetupBatch& batch) {
  using DU = DU32;
  using DS = hn::Rebind<std::int32_t, DI>;
  const DU du;
  const DS ds;
  const std::size_t lanes = hn::Lanes(du);
  const auto num_vertices = hn::Set(du, static_cast<std::uint32_t>(source.num_vertices));
  const auto base = hn::Set(du, static_cast<std::uint32_t>(source.base));
  const auto zero = hn::Zero(du);
  const auto* codes = reinterpret_cast<const std::int32_t*>(source.outcode);
  const bool cull_frustum = (context.cull & kCullFrustum) != 0;
  // Ids at or above num_vertices (or above 2^32 - 1 vertices: none) stop the run.
  const bool ids_fit = source.num_vertices <= 0xFFFFFFFFu;
  // The vertex pass's records are reached at random when the mesh's vertex
  // order does not follow its triangles: the corners of triangles
  // kPrefetchTriangles ahead are prefetched, so that their misses overlap.
  const std::size_t prefetch_end = 3 * end;
  while (ids_fit && t + lanes <= end) {
    if constexpr (kRecords) {
      const std::size_t from = 3 * (t + kPrefetchTriangles);
      const std::size_t to = std::min(prefetch_end, from + 3 * lanes);
      for (std::size_t c = from; c < to; ++c) {
        const std::uint32_t id = source.indices[c];
        if (id < source.num_vertices) {
          PrefetchLine(source.screen.x + (std::size_t{id} << kScreenRecordShift));
          PrefetchLine(source.outcode + id);
        }
      }
    }
    hn::Vec<DU> id[3];
    hn::LoadInterleaved3(du, source.indices + 3 * t, id[0], id[1], id[2]);
    auto bad = hn::Not(hn::Lt(id[0], num_vertices));
    bad = hn::Or(bad, hn::Not(hn::Lt(id[1], num_vertices)));
    bad = hn::Or(bad, hn::Not(hn::Lt(id[2], num_vertices)));
    if (!hn::AllFalse(du, bad)) return t;  // the loop reports it (or takes the ones before)
    hn::Vec<DU> slot[3];
    const auto corner0 =
        hn::Mul(hn::Add(hn::Iota(du, 0), hn::Set(du, static_cast<std::uint32_t>(t - source.begin))),
                hn::Set(du, 3u));
    for (int k = 0; k < 3; ++k) {
      slot[k] = source.per_corner ? hn::Add(corner0, hn::Set(du, static_cast<std::uint32_t>(k)))
                                  : hn::Sub(id[k], base);
    }
    auto all_out = hn::Set(du, 0xFFFFu), any_out = zero;
    for (int k = 0; k < 3; ++k) {
      const auto code = hn::BitCast(du, hn::GatherIndex(ds, codes, hn::BitCast(ds, slot[k])));
      all_out = hn::And(all_out, code);
      any_out = hn::Or(any_out, code);
    }
    const auto culled = cull_frustum ? hn::Ne(hn::And(all_out, hn::Set(du, kOutFrustumMask)), zero)
                                     : hn::FirstN(du, 0);
    const auto non_finite = hn::Ne(hn::And(any_out, hn::Set(du, kOutNonFinite)), zero);
    const auto clip = hn::AndNot(culled, hn::Ne(hn::And(any_out, hn::Set(du, kOutNeedsClip)), zero));
    const auto stop = hn::Or(non_finite, clip);
    const intptr_t first_stop = hn::FindFirstTrue(du, stop);
    const std::size_t n = first_stop < 0 ? lanes : static_cast<std::size_t>(first_stop);
    const auto taken = hn::FirstN(du, n);
    batch.counts.frustum += static_cast<std::int64_t>(hn::CountTrue(du, hn::And(culled, taken)));
    auto keep = hn::AndNot(culled, taken);
    if (context.cull & kCullBackface)
      keep = CullFacing<kRecords>(context, source.screen, slot, keep, batch);
    const auto prim = hn::Add(hn::Iota(du, 0), hn::Set(du, static_cast<std::uint32_t>(t)));
    const int at = packet.size;
    for (int k = 0; k < 3; ++k) hn::CompressStore(slot[k], keep, du, packet.slot[k].data() + at);
    packet.size += static_cast<int>(hn::CompressStore(prim, keep, du, packet.prim.data() + at));
    if (packet.size >= kPacketTriangles)
      SetupPacketT<kRecords>(context, source.screen, packet, batch);
    t += n;
    if (n < lanes) return t;
  }
  return t;
}

std::size_t CollectPacketSimd(const SetupContext& context, const PacketSource& source,
                              std::size_t t, std::size_t end, TrianglePacket& packet,
                              SetupBatch& batch) {
  return source.screen.fxy ? CollectPacketT<true>(context, source, t, end, packet, batch)
                           : CollectPacketT<false>(context, source, t, end, packet, batch);
}

// The smallest and largest of ids[0 .. n) below num_vertices (lo > hi when
// there is none), a full vector of ids at a time.
void IndexRangeSimd(const std::uint32_t* ids, std::size_t n, std::uint32_t num_vertices,
                    std::uint32_t* lo_out, std::uint32_t* hi_out) {
  const hn::ScalableTag<std::uint32_t> du;
  const std::size_t lanes = hn::Lanes(du);
  const auto limit = hn::Set(du, num_vertices);
  const auto none = hn::Set(du, 0xFFFFFFFFu);
  auto lo = none, hi = hn::Zero(du);
  std::size_t j = 0;
  for (; j + lanes <= n; j += lanes) {
    const auto id = hn::LoadU(du, ids + j);
    const auto valid = hn::Lt(id, limit);
    lo = hn::Min(lo, hn::IfThenElse(valid, id, none));
    hi = hn::Max(hi, hn::IfThenElseZero(valid, id));
  }
  std::uint32_t lo_scalar = hn::GetLane(hn::MinOfLanes(du, lo));
  std::uint32_t hi_scalar = hn::GetLane(hn::MaxOfLanes(du, hi));
  for (; j < n; ++j) {
    if (ids[j] >= num_vertices) continue;
    lo_scalar = std::min(lo_scalar, ids[j]);
    hi_scalar = std::max(hi_scalar, ids[j]);
  }
  *lo_out = lo_scalar;
  *hi_out = hi_scalar;
}

std::int64_t PacketCompiledTarget() { return HWY_TARGET; }

}  // namespace HWY_NAMESPACE
}  // namespace tessera::raster::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace tessera::raster::detail {

HWY_EXPORT(SetupPacketSimd);
HWY_EXPORT(CollectPacketSimd);
HWY_EXPORT(IndexRangeSimd);
HWY_EXPORT(PacketCompiledTarget);

namespace {

// The table slot of `target`, checked to hold the code compiled for it.
std::size_t PacketTableIndex(std::int64_t target) {
  const std::size_t index = TableIndex(target);
  if (HWY_DISPATCH_TABLE(PacketCompiledTarget)[index] == nullptr ||
      HWY_DISPATCH_TABLE(PacketCompiledTarget)[index]() != target) {
    Fail("setup",
         std::string("the packet setup has no code for target ") + hwy::TargetName(target));
  }
  return index;
}

}  // namespace

PacketSetup PacketSetupFor(std::int64_t target) {
  return HWY_DISPATCH_TABLE(SetupPacketSimd)[PacketTableIndex(target)];
}

PacketCollect PacketCollectFor(std::int64_t target) {
  return HWY_DISPATCH_TABLE(CollectPacketSimd)[PacketTableIndex(target)];
}

void IndexRange(std::int64_t target, const std::uint32_t* ids, std::size_t n,
                std::size_t num_vertices, std::uint32_t& lo, std::uint32_t& hi) {
  // Every uint32 id is below a count of 2^32 or more vertices.
  const auto limit = static_cast<std::uint32_t>(std::min<std::size_t>(num_vertices, 0xFFFFFFFFu));
  if (target != 0 && num_vertices <= 0xFFFFFFFFu) {
    HWY_DISPATCH_TABLE(IndexRangeSimd)[PacketTableIndex(target)](ids, n, limit, &lo, &hi);
    return;
  }
  lo = 0xFFFFFFFFu;
  hi = 0;
  for (std::size_t j = 0; j < n; ++j) {
    if (ids[j] >= num_vertices) continue;
    lo = std::min(lo, ids[j]);
    hi = std::max(hi, ids[j]);
  }
}

}  // namespace tessera::raster::detail
#endif  // HWY_ONCE
