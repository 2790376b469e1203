// The A-buffer's parts (raster.h RasterizeABuffer, docs/abuffer.md): coverage
// masks of a pixel from the three edge functions at every pattern sample at
// once (scalar reference and Highway kernel, bit-identical), and the bounded
// per-pixel fragment list with Carpenter's insertion, merging and overflow.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "core/core.h"
#include "raster/detail/setup.h"
#include "raster/detail/tile.h"

namespace tessera::raster::detail {

/// Per triangle, the exact change of edge e from a pixel's origin (its
/// top-left corner on the sub-pixel grid) to pattern sample s, plus the
/// edge's fill-rule bias: offset[e][s] = dx·oy_s − dy·ox_s + bias. With
/// |ox|, |oy| < 2^bits and |dx|, |dy| < 2^31 each term is below 2^(31+bits)
/// <= 2^47 in magnitude, and the sum with the edge value at the pixel origin
/// is the sample's biased edge value, which fits int64 (detail/fixed.h).
/// Entries past the pattern's count are 0; their mask bits are cleared.
struct MaskTable {
  static constexpr int kPadded = kMaxFragmentSamples + 16;  // + widest lane count (floats)
  int samples = 0;
  alignas(64) std::array<std::array<std::int64_t, kPadded>, 3> offset{};
};

void FillMaskTable(const RasterTriangle& t, const SampleContext& context, MaskTable& table);

/// The scalar reference: bit s set when the triangle covers sample s of
/// pixel (px, py) by TriangleCovers (the fill rule), for s < pattern count.
std::uint64_t CoverageMaskReference(const RasterTriangle& t, const SampleContext& context, int px,
                                    int py);

/// Coverage masks of pixels x0..x1 of row py into masks[0 .. x1 - x0]:
/// what CoverageMaskReference gives, from `table`, in SIMD lanes over the
/// samples.
struct MaskRow {
  const RasterTriangle* triangle = nullptr;
  const MaskTable* table = nullptr;
  int subpixel_bits = 8;
  int x0 = 0, x1 = -1, py = 0;
};
using MaskRowFn = void (*)(const MaskRow& row, std::uint64_t* masks);

struct MaskKernel {
  MaskRowFn run = nullptr;
  std::string name;  ///< ToString of its Isa
};

/// The mask kernel of a Highway target bit (TileKernel::target of
/// ChooseTileKernel, which validates the isa name); throws Error naming
/// `where` when the build has no code for it.
MaskKernel ChooseMaskKernel(std::int64_t target, const std::string& where);

/// The sample offsets of the pattern in pixels (fixed-point offset times
/// 2^-bits, exact), padded with zeros to a whole number of lanes.
///
/// The fused transparent kernel's int32 lanes (FrontBlockFn) put sample
/// j % samples of the (j / samples)-th pixel of a row into lane j, so that
/// a vector holds one pixel of a wide pattern or several of a narrow one:
/// lane_x, lane_y are that sample's fixed-point offsets and lane_pixel that
/// pixel, for j < max(samples, 16). reach_x and reach_y are the largest
/// |offset| in fixed point over the samples.
struct SampleOffsets {
  int samples = 0;
  alignas(64) std::array<double, MaskTable::kPadded> x{}, y{};
  alignas(64) std::array<std::int32_t, kMaxFragmentSamples> lane_x{}, lane_y{}, lane_pixel{};
  std::int64_t reach_x = 0, reach_y = 0;
};

void FillSampleOffsets(const SampleContext& context, SampleOffsets& offsets);

/// One pixel's per-sample depth work for an f32 depth format: the plane's
/// depth at sample s is d0 + ((px + x_s − x0)·ddx + (py + y_s − y0)·ddy),
/// clamped to [0, 1] and rounded to float — SampleDepth's operations in its
/// order, so every lane equals the scalar value bit for bit (px + x_s is
/// exact: it is the sample's fixed-point position times 2^-bits).
struct DepthPixel {
  const DepthPlane* plane = nullptr;
  const SampleOffsets* offsets = nullptr;
  int px = 0, py = 0;
  std::uint64_t mask = 0;   ///< the samples to work on
  bool reversed = false;    ///< kF32Reversed: larger is closer
  std::uint32_t id = 0;     ///< owner written where the depth test passes
};

/// Entries past the pattern's count that a depth kernel may load and store
/// back unchanged: one lane group less one, at most 8 doubles or 16 floats
/// per vector (the fused transparent kernel loads whole float vectors).
inline constexpr std::size_t kDepthLanePad = 16;

/// The opaque pass's strict depth test: for s in mask where the sample's
/// depth is closer than depth[s], depth[s] = it and owner[s] = id. depth and
/// owner hold the pixel's samples and kDepthLanePad entries past the
/// pattern's count (lanes past it are loaded and stored back unchanged).
using DepthTestFn = void (*)(const DepthPixel& pixel, float* depth, std::uint32_t* owner);
/// The depths of every sample lane of the pixel into out[0 .. samples),
/// whatever the mask (out holds samples + kDepthLanePad floats).
using DepthsFn = void (*)(const DepthPixel& pixel, float* out);

/// A transparent fragment's samples against the opaque surface (the fast
/// tile path): of the pixel's mask, `front` holds the samples whose depth is
/// strictly closer than opaque[s] and `undecided` those neither closer nor
/// farther (equal depths, whose order the surfaces' ids decide, and NaN);
/// nearest and farthest are the closest and farthest depth over `front`
/// (meaningless when it is empty).
struct FrontSamples {
  std::uint64_t front = 0;
  std::uint64_t undecided = 0;
  float nearest = 0.0f, farthest = 0.0f;
};
/// The front test of one pixel; `opaque` holds its samples and kDepthLanePad
/// entries past them (loaded, ignored).
using FrontFn = void (*)(const DepthPixel& pixel, const float* opaque, FrontSamples& out);

/// A transparent triangle over a rectangle of pixels (the fast tile path's
/// fused kernel): per pixel the coverage mask (MaskRow's, or full_mask where
/// the block descent found the block inside every edge) and, where it is not
/// empty, FrontSamples against the opaque depths; one call per rectangle
/// instead of a mask call per row and a front call per pixel. Row py's
/// opaque depths start at opaque + (py - y0) · opaque_row_stride, one pixel
/// after another (the sub-tile's sample layout).
struct FrontBlock {
  const RasterTriangle* triangle = nullptr;
  const SampleOffsets* offsets = nullptr;  ///< the kernel makes its edge tables from them
  const float* opaque = nullptr;
  std::size_t opaque_row_stride = 0;  ///< floats from one row's first pixel to the next's
  std::uint64_t full_mask = 0;
  int subpixel_bits = 8;
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1;  ///< at most kFrontBlockPixels pixels
  bool full = false;      ///< every sample of every pixel is covered
  bool reversed = false;  ///< kF32Reversed
};

/// The most pixels a FrontBlock may hold: an 8 × 8 block.
inline constexpr int kFrontBlockPixels = 64;

/// One covered pixel of a FrontBlock: its mask and the front test of it.
struct FrontPixel {
  int px = 0, py = 0;
  std::uint64_t mask = 0;
  FrontSamples front;
};

/// Writes the block's pixels with a non-empty mask, row-major, to out
/// (kFrontBlockPixels entries); returns how many. A pixel without front
/// samples may carry any nearest and farthest.
using FrontBlockFn = int (*)(const FrontBlock& block, FrontPixel* out);

/// Whether every biased edge value at every sample of the block's pixels
/// fits int32 (the kernel's narrow coverage lanes); from the edge values at
/// the box's corners and SampleOffsets' reach, so it may say no to some
/// boxes whose values do fit.
bool FrontBlockFitsInt32(const FrontBlock& block);

/// The fused transparent kernel of a Highway target bit (ChooseDepthKernel's
/// front_block); throws Error naming `where` when the build has no code for
/// it.
FrontBlockFn ChooseFrontBlockKernel(std::int64_t target, const std::string& where);

/// The opaque phase of the fast tile path for one triangle over a rectangle
/// of pixels, in one call (an f32 depth format): per pixel, row-major, the
/// coverage mask of MaskRow's kernel (or every sample when `full`; the
/// kernel makes FillMaskTable's table itself) and the depth test of
/// DepthTestFn over it. depth and owner point at pixel
/// (x0, y0)'s first sample; a pixel's samples follow one another and rows
/// are `row_stride` samples apart. What CoverageMaskReference per pixel and
/// DepthTestReference over its mask give, bit for bit.
struct OpaqueRect {
  const RasterTriangle* triangle = nullptr;
  const SampleOffsets* offsets = nullptr;
  int subpixel_bits = 8;
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1;
  bool full = false;  ///< every sample of the rectangle is covered
  bool reversed = false;
  std::uint32_t id = 0;
  float* depth = nullptr;
  std::uint32_t* owner = nullptr;
  std::size_t row_stride = 0;
};
using OpaqueRectFn = void (*)(const OpaqueRect& rect);

/// The crossing test of a row of finished lists: flags[k] |= kListCrossing
/// (abuffer_order.h) exactly when IsCrossingList says lists[k] is crossing.
/// Per sample rather than per pair: a lane keeps the farthest end of the
/// earlier fragments that cover its sample, and a fragment crosses one of
/// them when it begins no farther than that at a sample it covers.
struct PixelList;
struct CrossingRow {
  const PixelList* lists = nullptr;
  int count = 0;
  int samples = 0;  ///< coverage bits in use (1 to 64)
  bool reversed = false;
  std::uint8_t* flags = nullptr;
};
using CrossingRowFn = void (*)(const CrossingRow& row);

struct DepthKernel {
  DepthTestFn test = nullptr;
  DepthsFn depths = nullptr;
  FrontFn front = nullptr;
  FrontBlockFn front_block = nullptr;
  OpaqueRectFn opaque_rect = nullptr;
  CrossingRowFn crossing_row = nullptr;
};

/// The depth kernels of a Highway target bit (as ChooseMaskKernel).
DepthKernel ChooseDepthKernel(std::int64_t target, const std::string& where);

/// Scalar references of the kernels, by SampleDepth itself.
void DepthTestReference(const RasterTriangle& t, const SampleContext& context,
                        const DepthPixel& pixel, float* depth, std::uint32_t* owner);
void FrontSamplesReference(const RasterTriangle& t, const SampleContext& context,
                           const DepthPixel& pixel, const float* opaque, FrontSamples& out);
/// FrontBlockFn by CoverageMaskReference and FrontSamplesReference per pixel.
int FrontBlockReference(const SampleContext& context, const FrontBlock& block, FrontPixel* out);
/// OpaqueRectFn's reference (rect.offsets and rect.reversed unused).
void OpaqueRectReference(const RasterTriangle& t, const SampleContext& context,
                         const OpaqueRect& rect);

/// DepthCloser of core, inline: the per-sample loops and the list compare
/// depths far too often for a call each.
inline bool Closer(DepthFormat format, float a, float b) {
  return format == DepthFormat::kF32Reversed ? a > b : a < b;
}

/// The sort order of fragments: nearer depth first (DepthCloser), equal
/// depths by mesh id, then primitive id. A strict weak order.
bool FragmentBefore(DepthFormat format, const Fragment& a, const Fragment& b);

/// Merges b into a (same or different surface): union of coverage, nearer
/// depth, farther depth_far, the barycentrics of whichever holds the lowest
/// sample; a different surface's alpha combines as 1 − (1 − αa)(1 − αb)
/// and a keeps the nearer of the two surfaces' ids (an approximation).
void MergeFragment(DepthFormat format, Fragment& a, const Fragment& b);

/// One pixel's list in a tile's pool: `capacity` = budget + 1 slots (the
/// extra one holds a fragment while an overflow is merged away).
struct PixelList {
  Fragment* slots = nullptr;
  int count = 0;
  bool approximated = false;
  /// slots[0, count) are in arrival order, neither merged nor sorted yet
  /// (AppendFragment); SettleList makes them InsertFragment's list.
  bool arrival_order = false;
};

/// What insertions did, for stats.
struct ListCounts {
  std::int64_t insertions = 0;
  std::int64_t merged = 0;  ///< overflow merges of two different surfaces
  std::int64_t culled = 0;  ///< fragments removed behind a full opaque fragment
};

/// Carpenter's insertion of `f` (non-empty coverage) into `list` holding at
/// most `budget` fragments: a fragment of the same surface (mesh and
/// primitive id) absorbs f; otherwise f goes to its place in depth order.
/// An opaque fragment covering every sample (full_mask) removes the
/// fragments that begin behind its farthest sample. If the list then holds
/// budget + 1 fragments, its two deepest are merged (counted, the pixel
/// marked approximated).
void InsertFragment(DepthFormat format, int budget, std::uint64_t full_mask, const Fragment& f,
                    PixelList& list, ListCounts& counts);

/// InsertFragment when no fragment of the list has f's surface (the caller
/// knows: phase 3's opaque fragments of a pixel are of distinct surfaces,
/// none of them a transparent one's): the same list and counts, without
/// the search for f's surface.
void InsertNewSurface(DepthFormat format, int budget, std::uint64_t full_mask, const Fragment& f,
                      PixelList& list, ListCounts& counts);

/// InsertFragment deferred, for transparent fragments (alpha < 1, which
/// neither cull nor, while a list holds at most `budget` of them, overflow):
/// f is appended in arrival order; a list about to exceed the budget is
/// settled first and f inserted. `replay` holds `budget` fragments.
void AppendFragment(DepthFormat format, int budget, std::uint64_t full_mask, const Fragment& f,
                    PixelList& list, ListCounts& counts, Fragment* replay);

/// Turns an arrival-order list into exactly the list InsertFragment would
/// have built from the same fragments in the same order: sorted, when its
/// fragments are of distinct surfaces and no depth is NaN (FragmentBefore is
/// then a total order, and insertion only sorts); else replayed through
/// InsertFragment (the fan pieces of a clipped triangle, which merge).
/// `replay` holds list.count fragments. `distinct_surfaces`: the caller
/// knows that no two of the list's fragments are of one surface (a tile
/// without two pieces of one transparent triangle), so that only NaN depths
/// are looked for.
void SettleList(DepthFormat format, int budget, std::uint64_t full_mask, PixelList& list,
                Fragment* replay, bool distinct_surfaces);

}  // namespace tessera::raster::detail
