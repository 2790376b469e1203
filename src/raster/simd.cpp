// The tiled engine's SIMD tile kernel, written once against Highway and
// compiled for every x86 target (foreach_target.h). Per bin entry: boxes of
// at most kDirectSamples samples go to the small-triangle path (all the
// box's samples in lanes at once); larger ones take the block descent of
// block.cpp, then per block row lane-wide int64 edge values (exact adds of
// per-triangle lane offsets). Depth follows the contract's scalar reference
// operation by operation (Mul/Add/Div, never MulAdd; double for exact, fp32
// for fast), so every lane equals the reference's result bit for bit. No
// barycentrics: shading derives them on demand (scene::RayBarycentrics).
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "raster/simd.cpp"
#include "raster/detail/simd.h"

#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <optional>
#include <vector>

#include "raster/detail/fixed.h"
#include "raster/detail/prefetch.h"
#include "raster/detail/rows32-inl.h"
#include "raster/detail/tiled.h"

HWY_BEFORE_NAMESPACE();
namespace tessera::raster::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using DI = hn::ScalableTag<std::int64_t>;
using DD = hn::Rebind<double, DI>;
using DF = hn::Rebind<float, DI>;
static_assert(kTableLanes >= static_cast<int>(hn::MaxLanes(DI())),
              "per-lane tables are padded by the widest target's lanes");

// Per-triangle scratch of the block descent: edge_off[e][k] is the exact
// int64 change of edge e from a block row's first pixel origin to sample k
// of the row, max_off[e] its largest value over the row (a conservative
// bound for any partial row). On the stack up to 16 samples per pixel.
constexpr int kStackRowSamples = kBlockPx * 16 + kTableLanes;
struct EdgeScratch {
  std::int64_t stack[3][kStackRowSamples];
  std::vector<std::int64_t> heap;  // only for patterns of more than 16 samples
  std::int64_t* edge_off[3] = {};
  std::int64_t max_off[3] = {};

  explicit EdgeScratch(int row_samples) {
    const std::size_t n = static_cast<std::size_t>(row_samples) + kTableLanes;
    if (n <= kStackRowSamples) {
      for (int e = 0; e < 3; ++e) edge_off[e] = stack[e];
    } else {
      heap.assign(3 * n, 0);
      for (int e = 0; e < 3; ++e) edge_off[e] = heap.data() + e * n;
    }
    for (int e = 0; e < 3; ++e) std::fill(edge_off[e], edge_off[e] + n, std::int64_t{0});
  }
};

// edge_off for one triangle: per sample c_s = dx·oy - dy·ox (|c_s| < 2^(2·bits+32)),
// then one step of -dy·2^bits per pixel, by adds.
void FillEdgeOffsets(const RasterTriangle& t, const SampleContext& context, int row_samples,
                     EdgeScratch& r) {
  const int num_samples = static_cast<int>(context.sample_x->size());
  const int bits = context.subpixel_bits;
  for (int e = 0; e < 3; ++e) {
    const Edge& edge = t.edges[e];
    const std::int64_t step = -edge.dy * (std::int64_t{1} << bits);
    std::int64_t* out = r.edge_off[e];
    std::int64_t max_off = 0;
    for (int s = 0; s < num_samples; ++s) {
      out[s] = edge.dx * (*context.sample_y)[s] - edge.dy * (*context.sample_x)[s];
      max_off = s == 0 ? out[s] : std::max(max_off, out[s]);
    }
    for (int k = num_samples; k < row_samples; ++k) {
      out[k] = out[k - num_samples] + step;
      max_off = std::max(max_off, out[k]);
    }
    r.max_off[e] = max_off;
  }
}

// Loads the first n floats of a row's vector (n < Lanes at a row's tail)
// without touching memory past them. AVX2 and AVX-512 masked loads never
// read masked-off lanes (and avoid a copy through the stack, whose
// store-to-load forwarding stalls partial rows); Highway's MaskedLoad on
// SSE4 and EMU128 loads the whole vector, so those copy the tail.
hn::Vec<DD> LoadDepth(const float* p, std::size_t n) {
  const DF df;
  const DD dd;
  if (n >= hn::Lanes(dd)) return hn::PromoteTo(dd, hn::LoadU(df, p));
#if HWY_TARGET <= HWY_AVX2
  return hn::PromoteTo(dd, hn::MaskedLoad(hn::FirstN(df, n), df, p));
#else
  HWY_ALIGN float tmp[kTableLanes] = {};
  std::memcpy(tmp, p, n * sizeof(float));
  return hn::PromoteTo(dd, hn::LoadU(df, tmp));
#endif
}

struct TriangleLanes {
  hn::Vec<DD> x0, y0, d0, ddx, ddy;
  hn::Vec<DF> z0, dz1, dz2, twice_area;  // the fast contract's terms
  bool fast = false;  // depth by the fast contract (else the exact plane)
  std::int64_t bias[3];
};

TriangleLanes MakeTriangleLanes(const RasterTriangle& t, Precision precision) {
  const DD dd;
  const DF df;
  TriangleLanes l;
  l.fast = UsesFastDepth(t, precision);
  l.z0 = hn::Set(df, t.fast.z0);
  l.dz1 = hn::Set(df, t.fast.dz1);
  l.dz2 = hn::Set(df, t.fast.dz2);
  l.twice_area = hn::Set(df, t.fast.twice_area);
  l.x0 = hn::Set(dd, t.depth.x0);
  l.y0 = hn::Set(dd, t.depth.y0);
  l.d0 = hn::Set(dd, t.depth.d0);
  l.ddx = hn::Set(dd, t.depth.ddx);
  l.ddy = hn::Set(dd, t.depth.ddy);
  for (int k = 0; k < 3; ++k) l.bias[k] = t.edges[k].bias;
  return l;
}

// Per-frame constants of the depth arithmetic.
struct DepthLanes {
  bool reversed = true;
  int depth_bits = 0;  // 24 or 16 for the integer formats, else 0
  hn::Vec<DD> levels;
};

DepthLanes MakeDepthLanes(const TileTables& tab) {
  DepthLanes d;
  d.reversed = tab.format == DepthFormat::kF32Reversed;
  d.depth_bits = tab.depth_bits;
  d.levels = hn::Set(DD(), tab.depth_levels);
  return d;
}

// StoreDepth of clamped window depths d: the integer formats' quantization,
// then the float the format keeps (promoted back, exactly).
hn::Vec<DD> StoredValue(const DepthLanes& f, hn::Vec<DD> d) {
  if (f.depth_bits != 0) d = hn::Div(hn::Round(hn::Mul(d, f.levels)), f.levels);
  return hn::PromoteTo(DD(), hn::DemoteTo(DF(), d));
}

// The stored depth at sample positions (x, y) in pixels, as SampleDepth:
// d0 + ((x - x0)·ddx + (y - y0)·ddy), clamped as std::clamp does, then
// StoreDepth's quantization and the float it keeps (promoted back, exactly).
hn::Vec<DD> StoredDepth(const TriangleLanes& l, const DepthLanes& f, hn::Vec<DD> x,
                        hn::Vec<DD> y) {
  const DD dd;
  auto d = hn::Add(l.d0, hn::Add(hn::Mul(hn::Sub(x, l.x0), l.ddx),
                                 hn::Mul(hn::Sub(y, l.y0), l.ddy)));
  const auto zero = hn::Zero(dd), one = hn::Set(dd, 1.0);
  d = hn::IfThenElse(hn::Lt(d, zero), zero, hn::IfThenElse(hn::Lt(one, d), one, d));
  return StoredValue(f, d);
}

// The fast contract's stored depth from the lanes' unbiased edge values, as
// FastSampleDepth: int64 → double → float (exact, then one rounding), IEEE
// float division, separate multiplies and adds in its order, the clamp, and
// StoreDepth's quantization of the float.
hn::Vec<DD> StoredFastDepth(const TriangleLanes& l, const DepthLanes& f, const hn::Vec<DI> e[3]) {
  const DD dd;
  const DF df;
  const auto w1 = hn::Div(hn::DemoteTo(df, hn::ConvertTo(dd, e[1])), l.twice_area);
  const auto w2 = hn::Div(hn::DemoteTo(df, hn::ConvertTo(dd, e[2])), l.twice_area);
  auto z = hn::Add(l.z0, hn::Add(hn::Mul(w1, l.dz1), hn::Mul(w2, l.dz2)));
  const auto zero = hn::Zero(df), one = hn::Set(df, 1.0f);
  z = hn::IfThenElse(hn::Lt(z, zero), zero, hn::IfThenElse(hn::Lt(one, z), one, z));
  return StoredValue(f, hn::PromoteTo(dd, z));
}

// The stored depth of the lanes by the triangle's contract.
hn::Vec<DD> ContractDepth(const TriangleLanes& l, const DepthLanes& f, hn::Vec<DD> x,
                          hn::Vec<DD> y, const hn::Vec<DI> e[3]) {
  return l.fast ? StoredFastDepth(l, f, e) : StoredDepth(l, f, x, y);
}

// The lanes of one vector that survived coverage (and, when `tested`, the
// depth test), spilled for the scalar writes.
struct LaneOut {
  HWY_ALIGN double depth[kTableLanes];
  std::uint8_t bits[8] = {};

  void Spill(hn::Vec<DD> stored, hn::Mask<DI> m) {
    hn::Store(stored, DD(), depth);
    hn::StoreMaskBits(DI(), m, bits);
  }
  bool Has(std::size_t j) const { return (bits[j / 8] >> (j % 8)) & 1; }
};

void WriteSample(VisibilityBuffer& vis, std::size_t index, const LaneOut& out, std::size_t j,
                 std::uint32_t mesh_id, std::uint32_t prim) {
  vis.depth[index] = static_cast<float>(out.depth[j]);
  vis.mesh_id[index] = mesh_id;
  vis.prim_id[index] = prim;
}

// Writes the lanes `m` of a vector of contiguous samples from `index` on
// (stored depths and the ids); returns how many. AVX2 and AVX-512 store
// with hardware masks, which never touch the lanes left out (samples of a
// neighbouring tile may be another task's); the other targets write lane by
// lane.
std::int64_t WriteRowLanes(VisibilityBuffer& vis, std::size_t index, hn::Vec<DD> stored,
                           hn::Mask<DI> m, std::uint32_t mesh_id, std::uint32_t prim) {
#if HWY_TARGET <= HWY_AVX2
  const DI di;
  const DF df;
  const hn::Rebind<std::uint32_t, DI> du;
  std::uint8_t bits[8] = {};
  const std::size_t n = hn::StoreMaskBits(di, m, bits);
  (void)n;
  hn::BlendedStore(hn::DemoteTo(df, stored), hn::LoadMaskBits(df, bits), df,
                   vis.depth.data() + index);
  const auto m32 = hn::LoadMaskBits(du, bits);
  hn::BlendedStore(hn::Set(du, mesh_id), m32, du, vis.mesh_id.data() + index);
  hn::BlendedStore(hn::Set(du, prim), m32, du, vis.prim_id.data() + index);
  return static_cast<std::int64_t>(hn::CountTrue(di, m));
#else
  LaneOut out;
  out.Spill(stored, m);
  std::int64_t written = 0;
  for (std::size_t j = 0; j < hn::Lanes(DI()); ++j) {
    if (!out.Has(j)) continue;
    WriteSample(vis, index + j, out, j, mesh_id, prim);
    ++written;
  }
  return written;
#endif
}

// The samples of one block row [bx0, bx1] at pixel row py, whose edge
// values at the row's first pixel origin are row_e; returns how many were
// written.
std::int64_t RasterizeRow(const RasterTriangle& t, const TriangleLanes& l, std::uint32_t mesh_id,
                          const TileInput& input, const EdgeScratch& r, const std::int64_t row_e[3],
                          const PixelRect& row, bool full) {
  const DI di;
  const DD dd;
  const SampleContext& context = *input.context;
  const TileTables& tab = *input.tables;
  VisibilityBuffer& vis = *input.visibility;
  const std::size_t num_samples = tab.num_samples;
  const std::size_t count = static_cast<std::size_t>(row.x1 - row.x0 + 1) * num_samples;
  const std::size_t base =
      (static_cast<std::size_t>(row.y0) * context.width + row.x0) * num_samples;
  const std::size_t lanes = hn::Lanes(di);
  const DepthLanes f = MakeDepthLanes(tab);
  const hn::Vec<DI> start[3] = {hn::Set(di, row_e[0]), hn::Set(di, row_e[1]),
                                hn::Set(di, row_e[2])};
  const auto px = hn::Set(dd, static_cast<double>(row.x0));
  const auto py = hn::Set(dd, static_cast<double>(row.y0));
  std::int64_t written = 0;
  for (std::size_t k = 0; k < count; k += lanes) {
    auto m = hn::FirstN(di, count - k);
    hn::Vec<DI> e[3];
    for (int j = 0; j < 3; ++j) {
      e[j] = hn::Add(start[j], hn::LoadU(di, r.edge_off[j] + k));
      if (!full) m = hn::And(m, hn::Gt(hn::Add(e[j], hn::Set(di, l.bias[j])), hn::Set(di, -1)));
    }
    if (hn::AllFalse(di, m)) continue;
    const auto stored = ContractDepth(l, f, hn::Add(px, hn::LoadU(dd, tab.row_x.data() + k)),
                                      hn::Add(py, hn::LoadU(dd, tab.row_y.data() + k)), e);
    if (context.depth_test) {
      const auto old = LoadDepth(vis.depth.data() + base + k, std::min(lanes, count - k));
      const auto closer = f.reversed ? hn::Gt(stored, old) : hn::Lt(stored, old);
      m = hn::And(m, hn::RebindMask(di, closer));
      if (hn::AllFalse(di, m)) continue;
    }
    written += WriteRowLanes(vis, base + k, stored, m, mesh_id, t.prim);
  }
  return written;
}

// The small-triangle path: every sample of `box` (at most kDirectSamples,
// row-major, pattern samples innermost, as RasterizeTriangleRect visits
// them) in lanes. A lane's edge value is the exact edge value at the box's
// origin plus dx·fy - dy·fx, fx, fy its fixed-point offset from that origin:
// |dx|, |dy| < 2^31 and fx, fy < 2^20, so each product is below 2^51 and the
// difference below 2^52, an integer computed exactly in double and converted
// exactly to int64. Positions and depth follow SampleDepth's arithmetic (the
// positions are exact), so the lanes equal the reference's scalar results.
// Samples of a box are not contiguous, so the depth test runs per written lane.
std::int64_t RasterizeSmall(const RasterTriangle& t, std::uint32_t mesh_id,
                            const TileInput& input, const PixelRect& box) {
  const DI di;
  const DD dd;
  const SampleContext& context = *input.context;
  const TileTables& tab = *input.tables;
  VisibilityBuffer& vis = *input.visibility;
  const int bits = context.subpixel_bits;
  const SmallBox small = MakeSmallBox(box, context.width, tab.num_samples);
  const std::size_t n = small.n, base = small.base;
  const double* fx = tab.small_fx.data() + small.first;
  const double* fy = tab.small_fy.data() + small.first;
  const std::int64_t* index_off = tab.small_index.data() + small.first;
  const std::int64_t sx0 = std::int64_t{box.x0} << bits, sy0 = std::int64_t{box.y0} << bits;
  hn::Vec<DI> origin[3], bias[3];
  hn::Vec<DD> edge_dx[3], edge_dy[3];
  for (int j = 0; j < 3; ++j) {
    origin[j] = hn::Set(di, EvaluateEdge(t.edges[j], sx0, sy0));
    bias[j] = hn::Set(di, t.edges[j].bias);
    edge_dx[j] = hn::Set(dd, static_cast<double>(t.edges[j].dx));
    edge_dy[j] = hn::Set(dd, static_cast<double>(t.edges[j].dy));
  }
  const TriangleLanes l = MakeTriangleLanes(t, context.precision);
  const DepthLanes f = MakeDepthLanes(tab);
  const auto unit = hn::Set(dd, tab.unit);
  const auto px = hn::Set(dd, static_cast<double>(box.x0));
  const auto py = hn::Set(dd, static_cast<double>(box.y0));
  const std::size_t lanes = hn::Lanes(di);
  std::int64_t written = 0;
  for (std::size_t k = 0; k < n; k += lanes) {
    auto m = hn::FirstN(di, n - k);
    const auto x_fixed = hn::LoadU(dd, fx + k), y_fixed = hn::LoadU(dd, fy + k);
    hn::Vec<DI> e[3];
    for (int j = 0; j < 3; ++j) {
      const auto off = hn::Sub(hn::Mul(edge_dx[j], y_fixed), hn::Mul(edge_dy[j], x_fixed));
      e[j] = hn::Add(origin[j], hn::ConvertTo(di, off));
      m = hn::And(m, hn::Gt(hn::Add(e[j], bias[j]), hn::Set(di, -1)));
    }
    if (hn::AllFalse(di, m)) continue;
    const auto stored = ContractDepth(l, f, hn::Add(px, hn::Mul(x_fixed, unit)),
                                      hn::Add(py, hn::Mul(y_fixed, unit)), e);
    LaneOut out;
    out.Spill(stored, m);
    // The covered lanes one by one (at most 8: one byte of mask bits).
    for (unsigned bits = out.bits[0]; bits != 0; bits &= bits - 1) {
      const auto j = static_cast<std::size_t>(std::countr_zero(bits));
      const std::size_t index = base + static_cast<std::size_t>(index_off[k + j]);
      const float depth = static_cast<float>(out.depth[j]);
      if (context.depth_test &&
          !(f.reversed ? depth > vis.depth[index] : depth < vis.depth[index])) {
        continue;
      }
      WriteSample(vis, index, out, j, mesh_id, t.prim);
      ++written;
    }
  }
  return written;
}

// The farthest stored depth over the samples of pixels `block`, in lanes of
// at most 8 floats (a block row of one sample per pixel): min and max are
// exact, so the lanes' order does not matter. A row's tail goes one by
// one, reading nothing past the block.
float FarthestStored(const VisibilityBuffer& vis, const PixelRect& block, bool reversed) {
  const hn::CappedTag<float, 8> d;
  const std::size_t lanes = hn::Lanes(d);
  const std::size_t n =
      static_cast<std::size_t>(block.x1 - block.x0 + 1) * vis.pattern.offsets.size();
  auto acc = hn::Set(d, reversed ? 1.0f : 0.0f);
  float tail = reversed ? 1.0f : 0.0f;
  for (int y = block.y0; y <= block.y1; ++y) {
    const float* row = vis.depth.data() + vis.Index(block.x0, y, 0);
    std::size_t i = 0;
    for (; i + lanes <= n; i += lanes) {
      const auto v = hn::LoadU(d, row + i);
      acc = reversed ? hn::Min(acc, v) : hn::Max(acc, v);
    }
    for (; i < n; ++i) tail = reversed ? std::min(tail, row[i]) : std::max(tail, row[i]);
  }
  const float lane = hn::GetLane(reversed ? hn::MinOfLanes(d, acc) : hn::MaxOfLanes(d, acc));
  return reversed ? std::min(lane, tail) : std::max(lane, tail);
}

// A depth closer than any stored one.
float NearestPossible(DepthFormat format) {
  return format == DepthFormat::kF32Reversed ? HUGE_VALF : -HUGE_VALF;
}

// The nearest depth the hierarchical test compares with a block's farthest:
// one value per triangle under the fast depth (FastNearestDepth); none for
// the exact plane, whose nearest is taken per block (NearestBlockDepth).
std::optional<float> TriangleNearest(const RasterTriangle& t, const SampleContext& context) {
  if (!UsesFastDepth(t, context.precision)) return std::nullopt;
  return FastNearestDepth(t.fast, context.format);
}

// Whether pixels `part` (within one block, or a narrow box) already hold
// only samples at least as close as any the triangle can produce there:
// then no sample can pass the strict depth test. Their farthest depth is
// read when asked, never kept: a kept one would have to be refreshed after
// every write, and the tiny triangles that write most would pay for it.
bool HiddenBehind(const RasterTriangle& t, std::optional<float> triangle_nearest,
                  const TileInput& input, const PixelRect& part) {
  const SampleContext& context = *input.context;
  const float nearest =
      triangle_nearest
          ? *triangle_nearest
          : NearestBlockDepth(t, context.subpixel_bits, input.tables->bounds, part, context.format);
  const float farthest =
      FarthestStored(*input.visibility, part, context.format == DepthFormat::kF32Reversed);
  return !DepthCloser(context.format, nearest, farthest);
}

// The samples of one block the descent did not reject: rows whose largest
// edge values over the row (row start + max_off) leave some edge negative
// are skipped; the row start moves by dx·2^bits per row, exactly.
std::int64_t RasterizeBlock(const RasterTriangle& t, const TriangleLanes& l, std::uint32_t mesh_id,
                            const TileInput& input, const EdgeScratch& r, const PixelRect& block,
                            bool full) {
  const int bits = input.context->subpixel_bits;
  std::int64_t row_e[3], step[3];
  for (int j = 0; j < 3; ++j) {
    row_e[j] = EvaluateEdge(t.edges[j], std::int64_t{block.x0} << bits,
                            std::int64_t{block.y0} << bits);
    step[j] = t.edges[j].dx * (std::int64_t{1} << bits);
  }
  std::int64_t written = 0;
  for (int py = block.y0; py <= block.y1; ++py) {
    bool skip = false;
    // In 128 bits: a row's table reaches up to 7 pixels past the viewport,
    // where the int64 bound of fixed.h is not guaranteed.
    for (int j = 0; j < 3 && !full; ++j) {
      skip |= static_cast<__int128>(row_e[j]) + r.max_off[j] + l.bias[j] < 0;
    }
    if (!skip) {
      written += RasterizeRow(t, l, mesh_id, input, r, row_e,
                              PixelRect{block.x0, block.x1, py, py}, full);
    }
    for (int j = 0; j < 3; ++j) row_e[j] += step[j];
  }
  return written;
}

// The block descent of one triangle over its box within the tile.
void DescendBlocks(const RasterTriangle& t, std::uint32_t mesh_id, const TileInput& input,
                   const PixelRect& box, EdgeScratch& r, TileCounts& counts) {
  const SampleContext& context = *input.context;
  const TileTables& tab = *input.tables;
  const TriangleLanes l = MakeTriangleLanes(t, context.precision);
  // A box at most a block row wide (or, for the int32 kernel, kRows32Px):
  // its rows one after the other, with no descent (which would split it at
  // block edges and classify each part); the hierarchical depth skips it
  // only when every block it touches is nearer.
  const bool rows32 = kHaveRows32 && l.fast && tab.depth_bits == 0 &&
                      box.x1 - box.x0 < kRows32Px &&
                      EdgesFitInt32(t, context.subpixel_bits, tab.bounds, box);
  if (rows32 || box.x1 - box.x0 < kBlockPx) {
    ++counts.narrow;
    // The int32 rows test the triangle's nearest depth against the stored
    // depth they load anyway (RasterizeRows32), which rejects at least as
    // much as the box's farthest depth; the int64 rows test the box first
    // when it holds a block's worth of samples (below that the test costs
    // about what it can save).
    const bool tested =
        !rows32 && input.early_depth &&
        (box.x1 - box.x0 + 1) * (box.y1 - box.y0 + 1) * tab.num_samples >= kBlockPx * kBlockPx;
    if (tested && HiddenBehind(t, TriangleNearest(t, context), input, box)) {
      ++counts.narrow_rejected_hiz;
      return;
    }
    counts.rows32 += rows32;
    if (!rows32) FillEdgeOffsets(t, context, tab.row_samples, r);
    // Without the hierarchical depth, a nearest that rejects nothing.
    const float nearest = input.early_depth ? FastNearestDepth(t.fast, context.format)
                                            : NearestPossible(context.format);
    const std::int64_t written =
        rows32 ? RasterizeRows32(t, mesh_id, input, box, nearest, counts.rows32_behind)
               : RasterizeBlock(t, l, mesh_id, input, r, box, false);
    counts.written += written;
    return;
  }
  FillEdgeOffsets(t, context, tab.row_samples, r);
  const std::optional<float> nearest =
      input.early_depth ? TriangleNearest(t, context) : std::nullopt;
  // Blocks are aligned to the tile's origin (tile_px is a multiple of 8).
  for (int by = input.y0 + (box.y0 - input.y0) / kBlockPx * kBlockPx; by <= box.y1;
       by += kBlockPx) {
    for (int bx = input.x0 + (box.x0 - input.x0) / kBlockPx * kBlockPx; bx <= box.x1;
         bx += kBlockPx) {
      const PixelRect block{std::max(bx, box.x0), std::min(bx + kBlockPx - 1, box.x1),
                            std::max(by, box.y0), std::min(by + kBlockPx - 1, box.y1)};
      const BlockClass c = ClassifyBlock(t, context.subpixel_bits, tab.bounds, block);
      if (c.reject) {
        ++counts.blocks_rejected;
        continue;
      }
      if (input.early_depth && HiddenBehind(t, nearest, input, block)) {
        ++counts.blocks_rejected_hiz;
        continue;
      }
      ++(c.full ? counts.blocks_full : counts.blocks_partial);
      const std::int64_t written = RasterizeBlock(t, l, mesh_id, input, r, block, c.full);
      counts.written += written;
    }
  }
}

// A small triangle: its box's samples in lanes. No hierarchical test: for
// at most kDirectSamples samples, refreshing a block's farthest depth (64
// samples) costs more than the samples themselves (docs/performance.md).
void SmallTriangle(const RasterTriangle& t, std::uint32_t mesh_id, const TileInput& input,
                   const PixelRect& box, TileCounts& counts) {
  ++counts.direct;
  // The int32 lanes where the fast contract and a float format allow them.
  const bool int32 = UsesFastDepth(t, input.context->precision) &&
                     input.tables->depth_bits == 0 &&
                     SmallExtentFitsInt32(t, input.context->subpixel_bits);
  counts.direct32 += int32;
  const std::int64_t written =
      int32 ? RasterizeSmall32(t, mesh_id, input, box) : RasterizeSmall(t, mesh_id, input, box);
  counts.written += written;
}

// Bin entries between a record's prefetch and its use: a few triangles of
// work cover a memory latency. The depth under a record's box is not
// prefetched: its lines mostly are in cache (the tile's depth is 64 KB) and
// prefetching them cost more than it saved (docs/performance.md).
constexpr std::uint32_t kPrefetchAhead = 8;

// The lines of the record the tile stage reads (records are line-aligned).
void PrefetchRecord(const RasterTriangle& t, std::size_t bytes) {
  const auto* p = reinterpret_cast<const char*>(&t);
  for (std::size_t b = 0; b < bytes; b += 64) PrefetchLine(p + b);
}

// The lines the tile stage reads of bin entry i's record: its compact line,
// or `record_bytes` of its full record.
void PrefetchEntry(const ChunkView& chunk, std::uint32_t i, std::size_t record_bytes) {
  if (chunk.small != nullptr) {
    PrefetchLine(chunk.small + i);
  } else if (chunk.compact != nullptr) {
    PrefetchLine(chunk.compact + i);
  } else {
    PrefetchRecord(chunk.triangles[i], record_bytes);
  }
}

// The full record's bytes the tile stage reads under the frame's contract.
std::size_t RecordBytes(const TileInput& input) {
  return input.context->precision == Precision::kFast ? kFastRecordBytes : kExactRecordBytes;
}

// The record of bin entry i: the chunk's own, or (compact records) the
// small record or the wide one its stub indexes, expanded into `scratch`, or
// the full one a wide record indexes.
const RasterTriangle& Record(const ChunkView& chunk, std::uint32_t i, const TileInput& input,
                             RasterTriangle& scratch) {
  if (chunk.small != nullptr) {
    const SmallRecord& s = chunk.small[i];
    if (!s.wide()) {
      ExpandSmall(s, input.context->subpixel_bits, input.context->width, input.viewport_height,
                  scratch);
      return scratch;
    }
    i = s.prim;
  } else if (chunk.compact == nullptr) {
    return chunk.triangles[i];
  }
  const CompactTriangle& c = chunk.compact[i];
  if (c.full != kNoFullRecord) return chunk.triangles[c.full];
  ExpandCompact(c, scratch);
  return scratch;
}

// Replays the records of bin entries index[0 .. n) of one chunk against the tile.
void ReplayTriangles(const ChunkView& chunk, const std::uint32_t* index, std::size_t n,
                     const TileInput& input, EdgeScratch& scratch, TileCounts& counts) {
  const TileTables& tab = *input.tables;
  const std::size_t record_bytes = RecordBytes(input);
  RasterTriangle expanded;
  for (std::size_t k = 0; k < n; ++k) {
    // The set-up triangles of a pass (megabytes) have mostly left the cache
    // when the tile runs: fetch the record's lines the stage reads (one
    // small or compact line; 3 full ones under fast, 4 under exact)
    // kPrefetchAhead entries ahead.
    if (k + kPrefetchAhead < n) PrefetchEntry(chunk, index[k + kPrefetchAhead], record_bytes);
    const RasterTriangle& t = Record(chunk, index[k], input, expanded);
    const PixelRect box{std::max(t.px_min, input.x0), std::min(t.px_max, input.x1),
                        std::max(t.py_min, input.y0), std::min(t.py_max, input.y1)};
    if ((box.x1 - box.x0 + 1) * (box.y1 - box.y0 + 1) * tab.num_samples <= kDirectSamples) {
      SmallTriangle(t, chunk.mesh_id, input, box, counts);
    } else {
      DescendBlocks(t, chunk.mesh_id, input, box, scratch, counts);
    }
  }
}

// Indices merged from a tile's references and its row's large triangles per
// piece: large enough that the prefetch distance rarely crosses a piece.
constexpr std::size_t kMergedPiece = 256;

// Counts are summed locally and added once, so that tasks of neighbouring
// tiles do not write the shared per-tile array triangle by triangle.
// A tile reads few entries of each chunk's bin (sphere_1m: two or three),
// too few for ReplayTriangles' prefetch to get ahead of them, and the bin's
// references and records are scattered over the pass. So while one chunk
// replays, the references of the chunk after next and the first records of
// the next one are fetched (large triangles' rows are left to the replay).
void PrefetchBinStart(const ChunkView& chunk, const TileInput& input, bool records) {
  const ChunkBins& bins = *chunk.bins;
  const std::uint32_t* refs = bins.refs.data() + bins.begin[input.tile];
  const std::uint32_t n = bins.begin[input.tile + 1] - bins.begin[input.tile];
  if (!records) {
    if (n > 0) PrefetchLine(refs);
    return;
  }
  const std::size_t record_bytes = RecordBytes(input);
  for (std::uint32_t k = 0; k < std::min(n, kPrefetchAhead); ++k) {
    PrefetchEntry(chunk, refs[k], record_bytes);
  }
}

void RasterizeTileSimd(const TileInput& input, TileCounts& tile_counts) {
  const TileTables& tab = *input.tables;
  EdgeScratch scratch(tab.row_samples);
  TileCounts counts;
  for (std::size_t c = 0; c < input.num_chunks; ++c) {
    const ChunkView& chunk = input.chunks[c];
    if (c + 2 < input.num_chunks) PrefetchBinStart(input.chunks[c + 2], input, false);
    if (c + 1 < input.num_chunks) PrefetchBinStart(input.chunks[c + 1], input, true);
    TileBinReader reader(*chunk.bins, input.tile);
    if (reader.refs_only()) {  // no large triangle in the tile's row: the bin in place
      ReplayTriangles(chunk, reader.refs(), reader.num_refs(), input, scratch, counts);
      continue;
    }
    std::uint32_t piece[kMergedPiece];
    while (const std::size_t n = reader.Read(piece, kMergedPiece)) {
      ReplayTriangles(chunk, piece, n, input, scratch, counts);
    }
  }
  tile_counts += counts;
}

std::int64_t CompiledTarget() { return HWY_TARGET; }

}  // namespace HWY_NAMESPACE
}  // namespace tessera::raster::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace tessera::raster::detail {

HWY_EXPORT(RasterizeTileSimd);
HWY_EXPORT(CompiledTarget);

std::vector<std::int64_t> AvailableTargets() {
  std::vector<std::int64_t> out;
  const std::int64_t usable = hwy::SupportedTargets() & HWY_TARGETS;
  for (std::int64_t bits = usable; bits != 0; bits &= bits - 1) {
    const std::int64_t target = bits & -bits;
    // Only the targets an Isa names (SSSE3, compiled by foreach_target, is
    // not one: a CPU without SSE4 gets the scalar lanes).
    const bool named =
        target == HWY_EMU128 || target == HWY_SCALAR || TargetOfIsa(IsaOfTarget(target)) == target;
    if (named && HWY_DISPATCH_TABLE(RasterizeTileSimd)[TableIndex(target)] != nullptr) {
      out.push_back(target);
    }
  }
  return out;  // best first: lower bits are the wider targets
}

TileKernel ChooseTileKernel(Isa isa, const std::string& where) {
  const std::vector<std::int64_t> available = AvailableTargets();
  std::int64_t target = 0;
  if (isa == Isa::kAuto) {
    target = available.empty() ? HWY_EMU128 : available.front();
  } else {
    std::int64_t wanted = TargetOfIsa(isa);
    // The portable fallback is EMU128 or SCALAR, whichever this build has.
    if (wanted == HWY_EMU128 &&
        std::find(available.begin(), available.end(), HWY_SCALAR) != available.end()) {
      wanted = HWY_SCALAR;
    }
    if (std::find(available.begin(), available.end(), wanted) == available.end()) {
      std::string names;
      for (std::int64_t t : available) {
        names += std::string(names.empty() ? "" : ", ") + std::string(ToString(IsaOfTarget(t)));
      }
      Fail(where, "isa '" + std::string(ToString(isa)) +
                      "' is not supported by this CPU and build (available: " + names + ")");
    }
    target = wanted;
  }
  const std::size_t index = TableIndex(target);
  // The slot must hold the code compiled for that target (checked, not assumed).
  if (HWY_DISPATCH_TABLE(CompiledTarget)[index]() != target) {
    Fail(where, std::string("the SIMD dispatch table does not hold target ") +
                    hwy::TargetName(target));
  }
  const Isa chosen = IsaOfTarget(target);
  return TileKernel{HWY_DISPATCH_TABLE(RasterizeTileSimd)[index], chosen,
                    std::string(ToString(chosen)), target, nullptr};
}

}  // namespace tessera::raster::detail
#endif  // HWY_ONCE
