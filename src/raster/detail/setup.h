// Primitive setup: frustum cull by outcodes, homogeneous clip (near/far, and
// the guard band only when a vertex would snap out of the fixed-point range),
// fan triangulation, snap, zero-area / backface / small cull, and the edges,
// depth plane and attribute terms that the sample loop consumes.
//
// Per triangle, in this order:
//  1. All three outcodes share a frustum bit → culled (only with
//     kCullFrustum: a shortcut; clipping and the viewport give the same image).
//  2. Any vertex outside near or far → clip against those planes; then any
//     vertex outside the guard band → clip against its planes (geometry::
//     ClipPolygon; intersections interpolated from the inside vertex). A
//     polygon that vanishes counts as frustum-culled.
//  3. Fan (0, k, k+1) over the polygon; each piece keeps the triangle's prim
//     id and carries the barycentrics of its vertices in the original.
//  4. Per piece: divide, viewport (scene::ClipToScreen), snap (llround of
//     x·2^bits); doubled area 0 → zero-area; facing from the area's sign
//     (TwiceSignedArea > 0 is clockwise in NDC), culled if back-facing and
//     kCullBackface; reordered to positive winding; with kCullSmall culled if
//     its closed fixed-point bounding box holds no sample position.
//  5. Depth plane through the unsnapped (x_s, y_s, z/w) of the piece (the
//     true surface), or through the snapped positions if those are collinear.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <type_traits>
#include <vector>

#include "core/core.h"
#include "geometry/geometry.h"
#include "raster/detail/fixed.h"
#include "raster/detail/vertex.h"
#include "scene/scene.h"

namespace tessera::raster::detail {

/// Window depth as a plane over screen space: d(x, y) = d0 + ((x - x0)·ddx +
/// (y - y0)·ddy), x, y in pixels, evaluated in exactly that order.
struct DepthPlane {
  double x0 = 0.0, y0 = 0.0, d0 = 0.0;
  double ddx = 0.0, ddy = 0.0;

  double Evaluate(double x, double y) const { return d0 + ((x - x0) * ddx + (y - y0) * ddy); }
};

/// The fast contract's terms of one triangle (DESIGN's precision contracts,
/// docs/verification.md "The fast contract's bound"): the depth plane
/// evaluated in double at the three snapped vertices v0, v1, v2 (positive
/// winding) and rounded to fp32, z0 and the fp32 differences z1 - z0, z2 -
/// z0; and the doubled snapped area in fp32. (Their distance from the plane
/// is bounded in docs/verification.md; compare evaluates that bound from the
/// exact geometry, FastDepthBound, so setup keeps none.) When a
/// term is not a finite float (a plane steeper than fp32 can hold at a
/// vertex), `finite` is false and the triangle's samples take the exact
/// contract's depth.
struct FastDepth {
  float z0 = 0.0f, dz1 = 0.0f, dz2 = 0.0f;
  float twice_area = 1.0f;
  bool finite = false;
};

/// The plane through three (x, y, d) points, or false when their (x, y) are
/// collinear (the plane is vertical) or the gradient is not finite.
bool MakeDepthPlane(const std::array<glm::dvec3, 3>& points, DepthPlane& plane);

/// One triangle (or one fan piece of a clipped triangle) ready for the sample
/// loop. Vertices are in positive order (TwiceSignedArea > 0); `front`
/// records the facing before that reordering. Laid out by who reads it, on
/// 64-byte lines: the z-buffer under the fast contract reads the first three
/// lines (edges, box, fast terms, ids), under the exact one also the plane;
/// only the A-buffer reads the last two (its fragments' barycentrics).
struct alignas(64) RasterTriangle {
  std::array<Edge, 3> edges;      ///< edge k opposite vertex k
  int px_min = 0, px_max = -1;    ///< pixel bounding box, clamped to the viewport
  int py_min = 0, py_max = -1;
  FastDepth fast;
  std::uint32_t prim = 0;         ///< triangle index in the mesh
  bool front = true;
  DepthPlane depth;
  std::array<double, 3> inv_w{};  ///< 1 / clip w per vertex
  std::array<glm::dvec3, 3> bary; ///< barycentrics in the original triangle
};

/// Bytes of a record the z-buffer's tile stage reads under each contract
/// (what it prefetches).
inline constexpr std::size_t kFastRecordBytes = offsetof(RasterTriangle, depth);
inline constexpr std::size_t kExactRecordBytes =
    offsetof(RasterTriangle, depth) + sizeof(DepthPlane);
static_assert(kFastRecordBytes <= 3 * 64 && kExactRecordBytes <= 4 * 64,
              "the z-buffer reads three lines of a record under fast, four under exact");

/// The record the z-buffer's tile stage reads under the fast contract: one
/// 64-byte line where a RasterTriangle takes five. It keeps the snapped
/// vertices in positive order (|c| < 2^30, fixed.h), from which the tile
/// stage rebuilds the edges exactly (ExpandCompact), the pixel box (never
/// empty: a triangle whose box is clamped away is not stored; the viewport
/// is at most 65536 pixels a side), the fast terms and the prim id. A
/// triangle whose fast terms are not finite needs the exact plane, so its
/// RasterTriangle stays in the chunk's records and `full` indexes it.
inline constexpr std::uint32_t kNoFullRecord = 0xFFFFFFFFu;
struct alignas(64) CompactTriangle {
  std::int32_t x[3] = {}, y[3] = {};
  std::uint32_t prim = 0;
  std::uint32_t full = kNoFullRecord;
  float z0 = 0.0f, dz1 = 0.0f, dz2 = 0.0f, twice_area = 1.0f;
  std::uint16_t px_min = 0, px_max = 0, py_min = 0, py_max = 0;
};
static_assert(sizeof(CompactTriangle) == 64, "a compact record is one cache line");

/// The record a compact one stands for, as far as the z-buffer's tile stage
/// reads it (edges, box, fast terms, prim): equal to the RasterTriangle setup
/// made in those fields. The plane, barycentrics and facing are not set.
/// A pixel box, inclusive (px_min > px_max: empty), as records keep it.
struct PixelBox {
  int px_min = 0, px_max = -1, py_min = 0, py_max = -1;
};

/// The fields of a record the tile stage reads besides its edges.
inline void SetTileFields(const PixelBox& box, const FastDepth& fast, std::uint32_t prim,
                          RasterTriangle& t) {
  t.px_min = box.px_min;
  t.px_max = box.px_max;
  t.py_min = box.py_min;
  t.py_max = box.py_max;
  t.fast = fast;
  t.prim = prim;
}

inline void ExpandCompact(const CompactTriangle& c, RasterTriangle& t) {
  t.edges = MakeTriangleEdges(
      {FixedPoint{c.x[0], c.y[0]}, FixedPoint{c.x[1], c.y[1]}, FixedPoint{c.x[2], c.y[2]}});
  SetTileFields(PixelBox{c.px_min, c.px_max, c.py_min, c.py_max},
                FastDepth{c.z0, c.dz1, c.dz2, c.twice_area, true}, c.prim, t);
}

/// The 32-byte record of the z-buffer under the fast contract, for a
/// triangle whose extent (the larger side of its snapped vertices' box)
/// plus a pixel is below 2^15 fixed-point units (micro and small triangles,
/// and any whose edge values then fit int32) and whose fast terms are
/// finite. The vertices are kept relative to the origin of its pixel box,
/// (ox, oy)·2^bits, in int16: setup's box is max(0, lo >> bits), so an
/// offset lies in (-2^15, 2^15) (0 <= offset < extent + 2^bits unless the
/// box was clamped at 0, then |offset| <= extent). The box's far corner
/// and 2A follow from the vertices (SmallRecordBox, ExpandSmall). Any other
/// triangle gets a stub here, x[0] == kWideRecord (an offset never takes
/// that value), whose `prim` indexes the chunk's 64-byte CompactTriangles,
/// so that a bin indexes one array in submission order.
inline constexpr std::int16_t kWideRecord = -32768;
struct alignas(32) SmallRecord {
  std::uint16_t ox = 0, oy = 0;
  std::int16_t x[3] = {}, y[3] = {};
  std::uint32_t prim = 0;
  float z0 = 0.0f, dz1 = 0.0f, dz2 = 0.0f;

  bool wide() const { return x[0] == kWideRecord; }
};
static_assert(sizeof(SmallRecord) == 32, "two small records share a cache line");

/// Whether a triangle's extent (fixed point, the larger side of its snapped
/// vertices' box) plus a pixel is below 2^15 units: its vertices then fit a
/// SmallRecord's int16 offsets, and its edge values over its box fit int32
/// (the int32 kernels, SmallExtentFitsInt32).
inline bool ExtentBelow15Bits(std::int64_t extent, int bits) {
  return extent + (std::int64_t{1} << bits) < (std::int64_t{1} << 15);
}

/// ExtentBelow15Bits for a triangle whose snapped vertices' box is [lo, hi].
inline bool ExtentFitsSmallRecord(std::int64_t lo_x, std::int64_t hi_x, std::int64_t lo_y,
                                  std::int64_t hi_y, int bits) {
  return ExtentBelow15Bits(std::max(hi_x - lo_x, hi_y - lo_y), bits);
}

/// Whether a compact record fits a SmallRecord (the extent, and finite fast
/// terms: no full record).
inline bool FitsSmallRecord(const CompactTriangle& c, int bits) {
  return c.full == kNoFullRecord && ExtentFitsSmallRecord(std::min({c.x[0], c.x[1], c.x[2]}),
                                                          std::max({c.x[0], c.x[1], c.x[2]}),
                                                          std::min({c.y[0], c.y[1], c.y[2]}),
                                                          std::max({c.y[0], c.y[1], c.y[2]}), bits);
}

/// Fills `s` (in place: a record built elsewhere and copied would be read
/// back in 16-byte loads over narrower stores, which stalls) with the
/// triangle of snapped vertices (x[k], y[k]), pixel box origin (ox, oy),
/// prim id and fast terms; the extent must fit (ExtentFitsSmallRecord).
inline void FillSmallRecord(const std::int64_t x[3], const std::int64_t y[3], int ox, int oy,
                            int bits, std::uint32_t prim, float z0, float dz1, float dz2,
                            SmallRecord& s) {
  s.ox = static_cast<std::uint16_t>(ox);
  s.oy = static_cast<std::uint16_t>(oy);
  for (int k = 0; k < 3; ++k) {
    s.x[k] = static_cast<std::int16_t>(x[k] - (std::int64_t{ox} << bits));
    s.y[k] = static_cast<std::int16_t>(y[k] - (std::int64_t{oy} << bits));
  }
  s.prim = prim;
  s.z0 = z0;
  s.dz1 = dz1;
  s.dz2 = dz2;
}

/// The small record of a compact one that fits it.
inline void FillSmallRecord(const CompactTriangle& c, int bits, SmallRecord& s) {
  const std::int64_t x[3] = {c.x[0], c.x[1], c.x[2]}, y[3] = {c.y[0], c.y[1], c.y[2]};
  FillSmallRecord(x, y, c.px_min, c.py_min, bits, c.prim, c.z0, c.dz1, c.dz2, s);
}

/// The pixel box setup gave the triangle of a small record (not a stub) in
/// a viewport of width × height: from its origin to the vertices' largest
/// pixel, clamped.
inline PixelBox SmallRecordBox(const SmallRecord& s, int bits, int width, int height) {
  const int hi_x = (int{s.ox} << bits) + std::max({s.x[0], s.x[1], s.x[2]});
  const int hi_y = (int{s.oy} << bits) + std::max({s.y[0], s.y[1], s.y[2]});
  return PixelBox{s.ox, std::min(width - 1, hi_x >> bits), s.oy,
                  std::min(height - 1, hi_y >> bits)};
}

/// The record a small one stands for, as ExpandCompact (2A from the
/// vertices exactly as SetFastDepth computes it).
inline void ExpandSmall(const SmallRecord& s, int bits, int width, int height, RasterTriangle& t) {
  const std::int64_t origin_x = std::int64_t{s.ox} << bits;
  const std::int64_t origin_y = std::int64_t{s.oy} << bits;
  t.edges = MakeTriangleEdges({FixedPoint{origin_x + s.x[0], origin_y + s.y[0]},
                               FixedPoint{origin_x + s.x[1], origin_y + s.y[1]},
                               FixedPoint{origin_x + s.x[2], origin_y + s.y[2]}});
  // The doubled area (edge 0 at vertex 0), from the offsets in int32: each
  // difference is below 2^15, so each product is below 2^30 and the result,
  // the exact integer SetFastDepth converts, fits; an int32 converts to the
  // same float directly as through double (which holds it exactly).
  const std::int32_t ax = s.x[1] - s.x[0], ay = s.y[1] - s.y[0];
  const std::int32_t bx = s.x[2] - s.x[0], by = s.y[2] - s.y[0];
  SetTileFields(SmallRecordBox(s, bits, width, height),
                FastDepth{s.z0, s.dz1, s.dz2, static_cast<float>(ax * by - ay * bx), true}, s.prim,
                t);
}

/// Fills t.fast from t.edges (snapped vertices, edge k opposite vertex k)
/// and t.depth. Every setup path calls it last (when the context asks for
/// the fast terms), so records stay equal.
void SetFastDepth(RasterTriangle& t, int subpixel_bits);

/// Whether the triangle's samples take the fast contract's depth: under
/// that contract, when its fp32 terms are usable (else the exact depth).
inline bool UsesFastDepth(const RasterTriangle& t, Precision precision) {
  return precision == Precision::kFast && t.fast.finite;
}

/// The compact record of a set-up triangle whose box is not clamped away
/// (`full` left at kNoFullRecord).
CompactTriangle MakeCompact(const RasterTriangle& t);

/// Per-frame constants of setup.
struct SetupContext {
  FramePlanes planes;
  int width = 0;
  int height = 0;
  int subpixel_bits = 8;
  std::uint32_t cull = kCullNone;
  FrontFace front_face = FrontFace::kCcw;
  std::vector<std::int64_t> sample_x, sample_y;  ///< pattern offsets, fixed point
  /// Highway target bit of the SIMD code setup may run (the tiled engine's
  /// TileKernel::target); 0 runs the scalar code, which the reference keeps
  /// as the oracle. Either gives the same bits.
  std::int64_t target = 0;
  /// Whether setup fills each record's fast-contract terms (RasterTriangle::
  /// fast): only a z-buffer frame under the fast contract reads them.
  bool fast_depth = true;
  /// Whether setup stores CompactTriangles (SetupBatch::compact) instead of
  /// RasterTriangles: the tiled z-buffer under the fast contract, whose tile
  /// stage reads nothing else (implies fast_depth).
  bool compact = false;
};

/// Triangle counters by fate. Each input triangle gets exactly one of
/// frustum, backface, zero_area, small, rasterized; clipped counts the
/// triangles that went through any clip plane, independently.
struct SetupCounts {
  std::int64_t frustum = 0, backface = 0, zero_area = 0, small = 0, rasterized = 0;
  std::int64_t clipped = 0;
};

/// Screen position of one vertex, for the triangles of a batch that need no
/// clipping: the snapped and unsnapped viewport position, window depth z/w
/// and 1/w, exactly as setup computes them per fan piece. AoS: a corner
/// reads all of it at once.
struct ScreenPosition {
  FixedPoint fixed;
  double x = 0.0, y = 0.0, d = 0.0, inv_w = 0.0;
};

/// The screen positions of a batch's slots, SoA: packet setup gathers each
/// field for a vector of corners at once.
struct ScreenCorners {
  std::vector<std::int64_t> fx, fy;
  std::vector<double> x, y, d, inv_w;

  std::size_t size() const { return fx.size(); }
  void Resize(std::size_t n) {
    fx.resize(n), fy.resize(n), x.resize(n), y.resize(n), d.resize(n), inv_w.resize(n);
  }
  ScreenPosition At(std::size_t j) const {
    return ScreenPosition{{fx[j], fy[j]}, x[j], y[j], d[j], inv_w[j]};
  }
  void Set(std::size_t j, const ScreenPosition& p) {
    fx[j] = p.fixed.x, fy[j] = p.fixed.y, x[j] = p.x, y[j] = p.y, d[j] = p.d, inv_w[j] = p.inv_w;
  }
};

/// One vertex of the frame's vertex pass (MeshVertices): its unsnapped
/// and snapped screen position and window depth in 32 bytes, half a cache
/// line. AoS because setup reaches a whole-mesh array in index order, at
/// random when the mesh's vertex order does not follow its triangles: a
/// corner then costs one cache miss where SoA arrays cost one per field
/// (docs/performance.md). The snapped position fits int32 wherever it is
/// read (inside the guard band, fixed.h); 1/w is not kept, since only
/// compact records, which have none, are set up from these.
struct alignas(32) ScreenRecord {
  double x = 0.0, y = 0.0, d = 0.0;
  std::int32_t fx = 0, fy = 0;
};
static_assert(sizeof(ScreenRecord) == 32, "two vertices of the vertex pass share a cache line");
/// log2 of a ScreenRecord's size in 8-byte units.
inline constexpr int kScreenRecordShift = 2;
static_assert((8 << kScreenRecordShift) == sizeof(ScreenRecord));

/// Where setup gathers slot j's screen position: field[j << shift], from a
/// window's SoA arrays (shift 0) or the vertex pass's records (shift 2:
/// four 8-byte units per record). Records keep the snapped position as
/// one 8-byte unit (fxy: x in its low half, y in its high half) and no
/// 1/w, which then reads as 0.
struct CornerArrays {
  const std::int64_t *fx = nullptr, *fy = nullptr, *fxy = nullptr;
  const double *x = nullptr, *y = nullptr, *d = nullptr, *inv_w = nullptr;
  int shift = 0;

  CornerArrays() = default;
  CornerArrays(const ScreenCorners& s)  // NOLINT: a window's arrays convert implicitly
      : fx(s.fx.data()),
        fy(s.fy.data()),
        x(s.x.data()),
        y(s.y.data()),
        d(s.d.data()),
        inv_w(s.inv_w.data()) {}
  explicit CornerArrays(const ScreenRecord* r)
      : fxy(reinterpret_cast<const std::int64_t*>(&r->fx)),
        x(&r->x),
        y(&r->y),
        d(&r->d),
        shift(kScreenRecordShift) {}
  ScreenPosition At(std::size_t j) const {
    const std::size_t i = j << shift;
    FixedPoint fixed;
    if (fxy) {
      const ScreenRecord& r = reinterpret_cast<const ScreenRecord*>(x)[j];
      fixed = {r.fx, r.fy};
    } else {
      fixed = {fx[i], fy[i]};
    }
    return ScreenPosition{fixed, x[i], y[i], d[i], inv_w ? inv_w[i] : 0.0};
  }
};

/// The vertices one batch uses, transformed by setup itself (scratch reused
/// from batch to batch). A mesh in index order (grids, UV spheres, soups)
/// references a narrow index window per batch: slot = index - base, and
/// only slots some corner uses are transformed, so each vertex of the batch
/// is transformed once and the whole mesh never is. When the window is wider
/// than kWindowSlotsPerCorner slots per corner (a shuffled index buffer),
/// every corner gets its own slot instead: at most 3 transforms per
/// triangle, still no whole-mesh array. Either way the arithmetic per vertex
/// is TransformVertexRange's.
struct VertexWindow {
  ClipSpaceVertices clip;
  ScreenCorners screen;  ///< valid where used and clip.outcode has no clip bit
  std::vector<std::uint8_t> used;      ///< per slot: some corner of the batch reads it
  std::size_t base = 0;
  bool per_corner = false;
};

/// Window slots allowed per corner of the batch before setup switches to a
/// slot per corner: the window's scratch (and its used-mask pass) then stay
/// within 2x the per-corner arrays.
inline constexpr std::size_t kWindowSlotsPerCorner = 2;

/// Whether setup would give triangles [begin, end) of `mesh` a slot per
/// corner (their index window is wider than kWindowSlotsPerCorner slots per
/// corner): a mesh whose index order is not local, which the frame's vertex
/// pass then transforms once instead (MeshVertices).
bool WindowIsPerCorner(const SetupContext& context, const scene::Mesh& mesh, std::size_t begin,
                       std::size_t end);

/// The frame's vertex pass over one instance: every vertex of the mesh
/// transformed (slot = vertex) and, where it needs no clipping, projected
/// exactly as a batch's window does it, so setup reads the same bits from
/// either. Resize sizes it; MeshVertexRange fills vertices [begin, end),
/// ranges in parallel.
struct MeshVertices {
  ClipSpaceVertices clip;
  std::vector<ScreenRecord> records;

  void Resize(std::size_t n) {
    ResizeClipSpaceVertices(n, clip);
    records.resize(n);
  }
};
void MeshVertexRange(const SetupContext& context, const scene::Mesh& mesh, const glm::dmat4& mvp,
                     std::size_t begin, std::size_t end, MeshVertices& out);

/// Output of setting up a batch of triangles, with reusable scratch storage.
/// The allocator of a batch's compact records: its first buffer may be a
/// slice of an arena that the batch's owner keeps (the tiled engine packs a
/// pass's chunks into 2 MiB huge pages, so that a fresh frame faults them in
/// 512 times faster); any request the slice cannot hold, and a
/// default-constructed allocator, use the heap.
template <typename T>
struct SliceAllocator {
  using value_type = T;
  using propagate_on_container_move_assignment = std::true_type;
  using propagate_on_container_swap = std::true_type;
  T* slice = nullptr;
  std::size_t capacity = 0;

  SliceAllocator() = default;
  SliceAllocator(T* s, std::size_t c) noexcept : slice(s), capacity(c) {}
  template <typename U>
  SliceAllocator(const SliceAllocator<U>&) noexcept {}  // NOLINT: a rebound one has no slice
  T* allocate(std::size_t n) {
    return slice && n <= capacity ? slice : std::allocator<T>().allocate(n);
  }
  void deallocate(T* p, std::size_t n) noexcept {
    if (p != slice) std::allocator<T>().deallocate(p, n);
  }
  friend bool operator==(const SliceAllocator& a, const SliceAllocator& b) {
    return a.slice == b.slice;
  }
};

/// A batch's compact records.
using CompactVector = std::vector<CompactTriangle, SliceAllocator<CompactTriangle>>;
/// A batch's small records.
using SmallVector = std::vector<SmallRecord, SliceAllocator<SmallRecord>>;

struct SetupBatch {
  /// The records, or with SetupContext::compact the full records that the
  /// compact ones point to (CompactTriangle::full).
  std::vector<RasterTriangle> triangles;
  /// With SetupContext::compact: the batch's records in submission order,
  /// small ones or stubs of the wide (`compact`) ones.
  SmallVector small;
  CompactVector compact;  ///< with SetupContext::compact: the wide records
  SetupCounts counts;
  std::vector<geometry::ClipVertex> polygon, scratch;
  VertexWindow window;
  /// Milliseconds SetupTriangles spent in the vertex stage (transforming
  /// and projecting its windows), added up: the stats' raster.vertex.
  double vertex_ms = 0.0;
};

/// Where a batch comes from: triangles [begin, end) of `mesh`. Either the
/// whole mesh is already transformed into `vertices` (slot = vertex), and
/// with `records` projected too by the frame's vertex pass (MeshVertices;
/// null: setup projects per corner), or `vertices` is null and setup
/// transforms the vertices the batch uses with `mvp` (the instance's
/// projection · view · model) into the batch's window. `where` names the
/// scene and instance for error messages.
struct SetupSource {
  const scene::Mesh* mesh = nullptr;
  const ClipSpaceVertices* vertices = nullptr;
  std::size_t begin = 0, end = 0;
  const std::string* where = nullptr;
  const glm::dmat4* mvp = nullptr;
  const ScreenRecord* records = nullptr;
};

/// Triangles that need no clipping (their corners' screen positions are
/// cached), collected in submission order for packet setup: entry i has
/// prim id prim[i] and corner k at screen[slot[k][i]]. A multiple of every
/// target's int64 lane count (2 to 8), so that only a packet cut short by a
/// clipped triangle or the end of the batch has a partial vector. The
/// arrays hold a vector more: packet collection stores whole vectors and
/// flushes once kPacketTriangles are reached.
inline constexpr int kPacketTriangles = 32;
inline constexpr int kPacketCapacity = kPacketTriangles + 8;
struct TrianglePacket {
  std::array<std::array<std::uint32_t, kPacketCapacity>, 3> slot;
  std::array<std::uint32_t, kPacketCapacity> prim;
  int size = 0;
};

/// Packet setup (setup_simd.cpp): sets up the packet's triangles N per
/// vector and appends exactly the records, in the same order, and counts
/// exactly the fates that the scalar path (SetupUnclipped per triangle)
/// would. Lanes whose unsnapped positions give no depth plane take
/// SetupUnclipped. Leaves the packet empty.
using PacketSetup = void (*)(const SetupContext& context, const CornerArrays& screen,
                             TrianglePacket& packet, SetupBatch& batch);

/// The packet setup compiled for a Highway target bit (one AvailableTargets
/// of detail/simd.h names).
PacketSetup PacketSetupFor(std::int64_t target);

/// Where SetupTriangles' loop reads a batch's corners: the mesh's index
/// buffer, and per slot of the batch's vertex window its outcode and cached
/// screen position; slot = index - base, or 3 · (t - begin) + k with a slot
/// per corner.
struct PacketSource {
  const std::uint32_t* indices = nullptr;
  std::size_t num_vertices = 0;
  const std::uint32_t* outcode = nullptr;
  CornerArrays screen;
  std::size_t base = 0, begin = 0;
  bool per_corner = false;
};

/// Packet collection (setup_simd.cpp): SetupTriangles' loop N triangles per
/// vector from triangle t on: frustum-culled triangles are counted, the
/// others join the packet (set up whenever it reaches kPacketTriangles),
/// exactly as the loop does one by one; it stops at the first triangle the
/// loop must take itself (a corner index out of range, a non-finite vertex,
/// a clip) and when fewer than a vector of triangles remain before `end`.
/// Returns the first triangle it did not take.
using PacketCollect = std::size_t (*)(const SetupContext& context, const PacketSource& source,
                                      std::size_t t, std::size_t end, TrianglePacket& packet,
                                      SetupBatch& batch);

PacketCollect PacketCollectFor(std::int64_t target);

/// The smallest (lo) and largest (hi) of ids[0 .. n) that are below
/// num_vertices, lo > hi when none is: by the SIMD code of a Highway target,
/// or the scalar loop for target 0 (the same result).
void IndexRange(std::int64_t target, const std::uint32_t* ids, std::size_t n,
                std::size_t num_vertices, std::uint32_t& lo, std::uint32_t& hi);

/// The scalar setup of one triangle that needs no clipping, from its
/// corners' cached screen positions: appends its record (if it reaches the
/// sample loop) to batch.triangles and counts its fate.
void SetupUnclipped(const SetupContext& context, const CornerArrays& screen,
                    const std::array<std::uint32_t, 3>& slot, std::uint32_t prim,
                    SetupBatch& batch);

/// Appends a compact record to a batch: a small record where it fits
/// (FitsSmallRecord), else a stub and the wide record.
void AddCompact(const CompactTriangle& c, int bits, SetupBatch& batch);

/// With context.compact: turns the records batch.triangles[first ..] into
/// compact ones, in order. A record with finite fast terms leaves the full
/// records; one without stays (moved down to close the gaps) and its compact
/// record indexes it; one whose box is clamped away is dropped (no tile
/// would replay it). Without context.compact it does nothing.
void CompactRecords(const SetupContext& context, std::size_t first, SetupBatch& batch);

/// Appends the set-up pieces of the source's triangles, in submission order,
/// to batch.triangles and counts every triangle's fate. Throws Error for an
/// index out of range or a triangle using a non-finite vertex. With
/// context.target set (and the batch's own vertex window), triangles that
/// need no clipping take packet setup: the same records and counts. With
/// context.compact the records are compact ones (CompactRecords).
void SetupTriangles(const SetupContext& context, const SetupSource& source, SetupBatch& batch);

/// Whether the closed fixed-point box [x_min, x_max] × [y_min, y_max]
/// contains a sample position of the viewport.
bool BoxContainsSample(const SetupContext& context, const FixedPoint& lo, const FixedPoint& hi);

}  // namespace tessera::raster::detail
