// The vertex stage's SIMD kernel, written once against Highway and compiled
// for every x86 target (foreach_target.h): a window of vertices to clip space
// and outcodes with one vertex per double lane, in vertex.cpp's operation
// order (Mul/Add, never MulAdd; the build pins -ffp-contract=off), so every
// lane equals TransformVertexWindow's scalar result bit for bit; then the
// divide, viewport and snap of setup's screen positions, likewise.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "raster/vertex_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>
#include <cstring>
#include <string>

#include "core/core.h"
#include "raster/detail/fixed.h"
#include "raster/detail/setup.h"
#include "raster/detail/simd.h"
#include "raster/detail/vertex.h"

HWY_BEFORE_NAMESPACE();
namespace tessera::raster::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using DD = hn::ScalableTag<double>;
using DI = hn::Rebind<std::int64_t, DD>;
using DF = hn::Rebind<float, DD>;

// The widest target has 8 double lanes; stack blocks are sized for it.
constexpr std::size_t kMaxLanes = 8;
static_assert(kMaxLanes >= hn::MaxLanes(DD()), "stack blocks hold one vector");

// Where one block of lanes comes from and goes to: either straight into
// the mesh and the window, or into stack copies (gathered corners, tails).
struct LaneBlock {
  const float* x;
  const float* y;
  const float* z;
  double* out_x;
  double* out_y;
  double* out_z;
  double* out_w;
  std::uint32_t* out_code;
};

// clip = mvp · (x, y, z, 1) per lane, each row ((m0·x + m1·y) + (m2·z + m3)),
// then ComputeOutcode's plane distances (((nx·x + ny·y) + (nz·z + nw·w)) +
// offset) < 0 per plane, or kOutNonFinite when any coordinate is not finite.
void TransformBlock(const glm::dmat4& mvp, const FramePlanes& planes, const LaneBlock& b) {
  const DD d;
  const DI di;
  const auto x = hn::PromoteTo(d, hn::LoadU(DF(), b.x));
  const auto y = hn::PromoteTo(d, hn::LoadU(DF(), b.y));
  const auto z = hn::PromoteTo(d, hn::LoadU(DF(), b.z));
  // GLM is column-major: mvp[c][r] is row r of column c.
  const auto row = [&](int r) {
    return hn::Add(hn::Add(hn::Mul(hn::Set(d, mvp[0][r]), x), hn::Mul(hn::Set(d, mvp[1][r]), y)),
                   hn::Add(hn::Mul(hn::Set(d, mvp[2][r]), z), hn::Set(d, mvp[3][r])));
  };
  const auto cx = row(0);
  const auto cy = row(1);
  const auto cz = row(2);
  const auto cw = row(3);
  hn::StoreU(cx, d, b.out_x);
  hn::StoreU(cy, d, b.out_y);
  hn::StoreU(cz, d, b.out_z);
  hn::StoreU(cw, d, b.out_w);

  auto code = hn::Zero(di);
  for (int i = 0; i < kNumFramePlanes; ++i) {
    const glm::dvec4& n = planes.planes[i].normal;
    const auto dist =
        hn::Add(hn::Add(hn::Add(hn::Mul(hn::Set(d, n.x), cx), hn::Mul(hn::Set(d, n.y), cy)),
                        hn::Add(hn::Mul(hn::Set(d, n.z), cz), hn::Mul(hn::Set(d, n.w), cw))),
                hn::Set(d, planes.planes[i].offset));
    const auto outside = hn::RebindMask(di, hn::Lt(dist, hn::Zero(d)));
    code = hn::Or(code, hn::IfThenElseZero(outside, hn::Set(di, std::int64_t{1} << i)));
  }
  const auto finite = hn::And(hn::And(hn::IsFinite(cx), hn::IsFinite(cy)),
                              hn::And(hn::IsFinite(cz), hn::IsFinite(cw)));
  code = hn::IfThenElse(hn::RebindMask(di, finite), code, hn::Set(di, std::int64_t{kOutNonFinite}));
  HWY_ALIGN std::int64_t codes[kMaxLanes];
  hn::Store(code, di, codes);
  for (std::size_t l = 0; l < hn::Lanes(d); ++l) {
    b.out_code[l] = static_cast<std::uint32_t>(codes[l]);
  }
}

// Stack copies of one block's inputs and outputs.
struct StackBlock {
  HWY_ALIGN float x[kMaxLanes] = {}, y[kMaxLanes] = {}, z[kMaxLanes] = {};
  HWY_ALIGN double out_x[kMaxLanes], out_y[kMaxLanes], out_z[kMaxLanes], out_w[kMaxLanes];
  std::uint32_t out_code[kMaxLanes];

  LaneBlock Lanes() { return LaneBlock{x, y, z, out_x, out_y, out_z, out_w, out_code}; }
  // The first n lanes' results into slots [slot, slot + n) of `out`.
  void CopyOut(std::size_t n, std::size_t slot, ClipSpaceVertices& out) const {
    std::copy_n(out_x, n, out.x.data() + slot);
    std::copy_n(out_y, n, out.y.data() + slot);
    std::copy_n(out_z, n, out.z.data() + slot);
    std::copy_n(out_w, n, out.w.data() + slot);
    std::copy_n(out_code, n, out.outcode.data() + slot);
  }
};

LaneBlock WindowBlock(const scene::Mesh& mesh, std::size_t vertex, std::size_t slot,
                      ClipSpaceVertices& out) {
  return LaneBlock{mesh.x.data() + vertex, mesh.y.data() + vertex,   mesh.z.data() + vertex,
                   out.x.data() + slot,    out.y.data() + slot,      out.z.data() + slot,
                   out.w.data() + slot,    out.outcode.data() + slot};
}

// Slot slot_first + j gets vertex first + j for every j < count: setup's
// window (slot_first 0) writes its unused slots too, since the window's
// vertices all exist and nothing reads those slots, so whole vectors load
// and store without a mask; a whole-mesh range has slot = vertex.
void TransformSpanSimd(const scene::Mesh& mesh, const glm::dmat4& mvp, const FramePlanes& planes,
                       std::size_t first, std::size_t count, std::size_t slot_first,
                       ClipSpaceVertices& out) {
  const std::size_t lanes = hn::Lanes(DD());
  std::size_t j = 0;
  for (; j + lanes <= count; j += lanes) {
    TransformBlock(mvp, planes, WindowBlock(mesh, first + j, slot_first + j, out));
  }
  if (j == count) return;
  StackBlock tail;
  const std::size_t n = count - j;
  std::copy_n(mesh.x.data() + first + j, n, tail.x);
  std::copy_n(mesh.y.data() + first + j, n, tail.y);
  std::copy_n(mesh.z.data() + first + j, n, tail.z);
  TransformBlock(mvp, planes, tail.Lanes());
  tail.CopyOut(n, slot_first + j, out);
}

// Slot j gets vertex ids[j], gathered into lanes on the stack; an id that is
// not a vertex of the mesh reads vertex 0 instead (setup reports the id and
// never reads its slot).
void TransformListSimd(const scene::Mesh& mesh, const glm::dmat4& mvp, const FramePlanes& planes,
                       const std::uint32_t* ids, std::size_t count, ClipSpaceVertices& out) {
  const std::size_t num_vertices = mesh.num_vertices();
  if (num_vertices == 0) return;
  const std::size_t lanes = hn::Lanes(DD());
  StackBlock block;
  for (std::size_t j = 0; j < count; j += lanes) {
    const std::size_t n = std::min(lanes, count - j);
    for (std::size_t l = 0; l < n; ++l) {
      const std::size_t i = ids[j + l] < num_vertices ? ids[j + l] : 0;
      block.x[l] = mesh.x[i];
      block.y[l] = mesh.y[i];
      block.z[l] = mesh.z[i];
    }
    if (n == lanes) {
      LaneBlock b = WindowBlock(mesh, 0, j, out);
      b.x = block.x;
      b.y = block.y;
      b.z = block.z;
      TransformBlock(mvp, planes, b);
    } else {
      TransformBlock(mvp, planes, block.Lanes());
      block.CopyOut(n, j, out);
    }
  }
}

// std::llround per lane, bit for bit: round half away from zero as
// trunc(v) ± 1 when |v - trunc(v)| >= 0.5 (the difference is exact, and
// adding 1 to an integer below 2^53 is too). Vertices that need no
// clipping snap far inside the int64 range; lanes at 2^62 or beyond, or NaN
// (slots setup never reads), become 0 so that no conversion overflows.
hn::Vec<DI> RoundHalfAwayToInt(hn::Vec<DD> v) {
  const DD d;
  v = hn::IfThenElseZero(hn::Lt(hn::Abs(v), hn::Set(d, 0x1p62)), v);
  const auto whole = hn::Trunc(v);
  const auto away = hn::Ge(hn::Abs(hn::Sub(v, whole)), hn::Set(d, 0.5));
  const auto step = hn::CopySign(hn::Set(d, 1.0), v);
  return hn::ConvertTo(DI(), hn::Add(whole, hn::IfThenElseZero(away, step)));
}

// setup.cpp's Project per lane: scene::ClipToScreen's
// ((x/w + 1)·0.5)·W and ((1 - y/w)·0.5)·H, SnapToFixed's llround(s·2^bits),
// z/w and 1/w, each in that operation order.
struct ProjectedLanes {
  hn::Vec<DD> x, y, d, inv_w;
  hn::Vec<DI> fx, fy;
};

// The lanes of slots [j, j + lanes) of `clip`, of which the first n exist
// (the tail through a padded copy, w = 1 in unused lanes).
HWY_INLINE ProjectedLanes ProjectLanes(const ProjectionParams& params,
                                       const ClipSpaceVertices& clip, std::size_t j,
                                       std::size_t n) {
  const DD d;
  const std::size_t lanes = hn::Lanes(d);
  const auto one = hn::Set(d, 1.0);
  const auto half = hn::Set(d, 0.5);
  const auto scale = hn::Set(d, FixedScale(params.subpixel_bits));
  const double* x = clip.x.data() + j;
  const double* y = clip.y.data() + j;
  const double* z = clip.z.data() + j;
  const double* w = clip.w.data() + j;
  HWY_ALIGN double in[4][kMaxLanes];
  if (n < lanes) {
    std::fill_n(&in[0][0], 4 * kMaxLanes, 0.0);
    std::fill_n(in[3], lanes, 1.0);
    std::copy_n(x, n, in[0]);
    std::copy_n(y, n, in[1]);
    std::copy_n(z, n, in[2]);
    std::copy_n(w, n, in[3]);
    x = in[0], y = in[1], z = in[2], w = in[3];
  }
  const auto vw = hn::LoadU(d, w);
  ProjectedLanes p;
  p.x = hn::Mul(hn::Mul(hn::Add(hn::Div(hn::LoadU(d, x), vw), one), half),
                hn::Set(d, static_cast<double>(params.width)));
  p.y = hn::Mul(hn::Mul(hn::Sub(one, hn::Div(hn::LoadU(d, y), vw)), half),
                hn::Set(d, static_cast<double>(params.height)));
  p.d = hn::Div(hn::LoadU(d, z), vw);
  p.inv_w = hn::Div(one, vw);
  p.fx = RoundHalfAwayToInt(hn::Mul(p.x, scale));
  p.fy = RoundHalfAwayToInt(hn::Mul(p.y, scale));
  return p;
}

// Every slot of `clip` into `screen`'s arrays, which get a vector of room
// past the end for the last whole vector.
void ProjectWindowSimd(const ProjectionParams& params, const ClipSpaceVertices& clip,
                       ScreenCorners& screen) {
  const DD d;
  const DI di;
  const std::size_t lanes = hn::Lanes(d);
  const std::size_t count = clip.x.size();
  screen.Resize(count + lanes);
  for (std::size_t j = 0; j < count; j += lanes) {
    const ProjectedLanes p = ProjectLanes(params, clip, j, std::min(lanes, count - j));
    hn::StoreU(p.x, d, screen.x.data() + j);
    hn::StoreU(p.y, d, screen.y.data() + j);
    hn::StoreU(p.d, d, screen.d.data() + j);
    hn::StoreU(p.inv_w, d, screen.inv_w.data() + j);
    hn::StoreU(p.fx, di, screen.fx.data() + j);
    hn::StoreU(p.fy, di, screen.fy.data() + j);
  }
  screen.Resize(count);
}

// Slots [begin, end) of `clip` into records[begin, end): lanes go through
// the stack into the records' fields.
void ProjectRecordsSimd(const ProjectionParams& params, const ClipSpaceVertices& clip,
                        std::size_t begin, std::size_t end, ScreenRecord* records) {
  const DD d;
  const DI di;
  const std::size_t lanes = hn::Lanes(d);
  HWY_ALIGN double x[kMaxLanes], y[kMaxLanes], depth[kMaxLanes];
  HWY_ALIGN std::int64_t fx[kMaxLanes], fy[kMaxLanes];
  for (std::size_t j = begin; j < end; j += lanes) {
    const std::size_t n = std::min(lanes, end - j);
    const ProjectedLanes p = ProjectLanes(params, clip, j, n);
    hn::Store(p.x, d, x);
    hn::Store(p.y, d, y);
    hn::Store(p.d, d, depth);
    hn::Store(p.fx, di, fx);
    hn::Store(p.fy, di, fy);
    for (std::size_t l = 0; l < n; ++l) {
      ScreenRecord& r = records[j + l];
      r.x = x[l], r.y = y[l], r.d = depth[l];
      // Read only where the vertex needs no clipping, inside the guard
      // band, where the snapped position fits int32.
      r.fx = static_cast<std::int32_t>(fx[l]);
      r.fy = static_cast<std::int32_t>(fy[l]);
    }
  }
}

std::int64_t VertexCompiledTarget() { return HWY_TARGET; }

}  // namespace HWY_NAMESPACE
}  // namespace tessera::raster::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace tessera::raster::detail {

HWY_EXPORT(TransformSpanSimd);
HWY_EXPORT(TransformListSimd);
HWY_EXPORT(ProjectWindowSimd);
HWY_EXPORT(ProjectRecordsSimd);
HWY_EXPORT(VertexCompiledTarget);

namespace {

// The table slot of `target`, checked to hold that target's code (the tile
// kernel's choice already checked that this build and CPU run it).
std::size_t VertexTableIndex(std::int64_t target) {
  const std::size_t index = TableIndex(target);
  if (HWY_DISPATCH_TABLE(VertexCompiledTarget)[index] == nullptr ||
      HWY_DISPATCH_TABLE(VertexCompiledTarget)[index]() != target) {
    Fail("vertex stage",
         std::string("the SIMD vertex kernel has no code for target ") + hwy::TargetName(target));
  }
  return index;
}

}  // namespace

void TransformVertexWindowSimd(std::int64_t target, const scene::Mesh& mesh, const glm::dmat4& mvp,
                               const FramePlanes& planes, std::size_t first, std::size_t count,
                               ClipSpaceVertices& out) {
  const auto run = HWY_DISPATCH_TABLE(TransformSpanSimd)[VertexTableIndex(target)];
  run(mesh, mvp, planes, first, count, 0, out);
}

void TransformVertexRangeSimd(std::int64_t target, const scene::Mesh& mesh, const glm::dmat4& mvp,
                              const FramePlanes& planes, std::size_t begin, std::size_t end,
                              ClipSpaceVertices& out) {
  const auto run = HWY_DISPATCH_TABLE(TransformSpanSimd)[VertexTableIndex(target)];
  run(mesh, mvp, planes, begin, end - begin, begin, out);
}

void TransformVertexListSimd(std::int64_t target, const scene::Mesh& mesh, const glm::dmat4& mvp,
                             const FramePlanes& planes, const std::uint32_t* ids, std::size_t count,
                             ClipSpaceVertices& out) {
  const auto run = HWY_DISPATCH_TABLE(TransformListSimd)[VertexTableIndex(target)];
  run(mesh, mvp, planes, ids, count, out);
}

void ProjectVerticesSimd(std::int64_t target, const ProjectionParams& params,
                         const ClipSpaceVertices& clip, ScreenCorners& screen) {
  const auto run = HWY_DISPATCH_TABLE(ProjectWindowSimd)[VertexTableIndex(target)];
  run(params, clip, screen);
}

void ProjectVertexRecordsSimd(std::int64_t target, const ProjectionParams& params,
                              const ClipSpaceVertices& clip, std::size_t begin, std::size_t end,
                              ScreenRecord* records) {
  const auto run = HWY_DISPATCH_TABLE(ProjectRecordsSimd)[VertexTableIndex(target)];
  run(params, clip, begin, end, records);
}

}  // namespace tessera::raster::detail
#endif  // HWY_ONCE
