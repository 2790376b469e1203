// The A-buffer's tile stage, fast path (detail/abuffer_tile.h
// RasterizeABufferTile): the lists of RasterizeABufferTileSimple, bit for
// bit, with the work arranged for the cache and SIMD lanes. Per sub-tile of
// kABufferSubTilePx pixels, the same three phases (opaque per-sample depth
// test; transparent fragments; each pixel's opaque samples as fragments), but
//  - the sub-tile's lists and per-sample depth and owner fit in the core's
//    L2 cache while its triangles run (a whole 64 px tile's do not: each list
//    access missed it);
//  - a transparent fragment is appended to its pixel's list in arrival order
//    and each list sorted once before phase 3 (SettleList), instead of a
//    sorted insertion per fragment;
//  - the front test against the opaque surface and the nearest and farthest
//    depth of a transparent fragment come from one SIMD kernel per pixel
//    (f32 formats; ties, zero depths and u24/u16 take the scalar loop).
#include "raster/detail/abuffer_tile.h"

#include <sys/mman.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <vector>

#include "raster/detail/abuffer_order.h"
#include "raster/detail/abuffer_run.h"
#include "raster/detail/prefetch.h"

namespace tessera::raster::detail {

namespace {

// BaryAt's two barycentrics that a fragment keeps, into f.b1 and f.b2:
// PerspectiveBary's operations for them, without the third division.
void StoreBary(const RasterTriangle& t, const SamplePoint& at, Fragment& f) {
  const double q0 = static_cast<double>(EvaluateEdge(t.edges[0], at.x, at.y)) * t.inv_w[0];
  const double q1 = static_cast<double>(EvaluateEdge(t.edges[1], at.x, at.y)) * t.inv_w[1];
  const double q2 = static_cast<double>(EvaluateEdge(t.edges[2], at.x, at.y)) * t.inv_w[2];
  const double den = (q0 + q1) + q2;
  f.b1 = static_cast<float>(((q0 * t.bary[0].y + q1 * t.bary[1].y) + q2 * t.bary[2].y) / den);
  f.b2 = static_cast<float>(((q0 * t.bary[0].z + q1 * t.bary[1].z) + q2 * t.bary[2].z) / den);
}

// The farthest of a run of opaque depths (the largest, or the smallest when
// kReversed) and whether one is NaN, in eight independent lanes that the
// compiler vectorizes (one lane's chain of compares was 3% of the tile
// stage on glass). Lane order changes nothing the result is used for: the
// extreme of numbers is order-free but for the sign of a zero, and +0 and
// -0 compare equal.
struct FarthestLanes {
  static constexpr std::size_t kLanes = 8;
  explicit FarthestLanes(float first) { std::fill_n(lane, kLanes, first); }

  // v if it is farther than `to` (NaN never is).
  template <bool kReversed>
  static float Farther(float v, float to) {
    return (kReversed ? v < to : v > to) ? v : to;
  }

  template <bool kReversed>
  void Add(const float* d, std::size_t n) {
    std::size_t k = 0;
    for (; k + kLanes <= n; k += kLanes) {
      for (std::size_t l = 0; l < kLanes; ++l) {
        const float v = d[k + l];
        any_nan |= v != v;
        lane[l] = Farther<kReversed>(v, lane[l]);
      }
    }
    for (; k < n; ++k) {
      any_nan |= d[k] != d[k];
      lane[0] = Farther<kReversed>(d[k], lane[0]);
    }
  }

  template <bool kReversed>
  float Farthest() const {
    float farthest = lane[0];
    for (std::size_t l = 1; l < kLanes; ++l) farthest = Farther<kReversed>(lane[l], farthest);
    return farthest;
  }

  float lane[kLanes];
  int any_nan = 0;
};

// The fast run of one sub-tile: ABufferRun's phases with triangles outside
// the sub-tile skipped, transparent fragments appended in arrival order (the
// SIMD front test where it decides every sample) and each list settled
// before its opaque fragments go in.
class FastRun : public ABufferRun {
 public:
  // `area` is the sub-tile whose lists and samples are in the scratch.
  // `distinct_surfaces`: no two of the transparent triangles are of one
  // surface (SettleList's).
  FastRun(const ABufferContext& context, const std::vector<ABufferTriangle>& triangles,
          ABufferScratch& scratch, const TileRect& area, bool distinct_surfaces)
      : ABufferRun(context, triangles, scratch, area),
        bounds_(MakeSampleBounds(*context.sample)),
        distinct_surfaces_(distinct_surfaces) {}

  bool Touches(const RasterTriangle& t) const {
    return t.px_min <= area_.x1 && t.px_max >= area_.x0 && t.py_min <= area_.y1 &&
           t.py_max >= area_.y0;
  }

  // Phase 1 for opaque triangle i. For the f32 formats one fused kernel
  // call (coverage mask and depth test, OpaqueRectFn) per triangle of at
  // most a block's worth of pixels, else per block of the descent that the
  // block test does not reject (without masks where it accepts the whole
  // block): no call per row and per pixel, which cost more than the work
  // on a mesh of pixel-sized triangles.
  void Opaque(std::uint32_t i) {
    const RasterTriangle& t = *tris_[i].triangle;
    if (!Touches(t)) return;
    if (!float_depth_) {
      ABufferRun::Opaque(i);
      return;
    }
    const PixelRect box{std::max(t.px_min, area_.x0), std::min(t.px_max, area_.x1),
                        std::max(t.py_min, area_.y0), std::min(t.py_max, area_.y1)};
    OpaqueRect rect;
    rect.triangle = &t;
    rect.offsets = c_.offsets;
    rect.subpixel_bits = sc_.subpixel_bits;
    rect.reversed = reversed_;
    rect.id = i;
    rect.row_stride = static_cast<std::size_t>(area_.width()) * samples_;
    if ((box.x1 - box.x0 + 1) * (box.y1 - box.y0 + 1) <= kBlockPx * kBlockPx) {
      OpaqueIn(box, rect);
      return;
    }
    for (int by = area_.y0 + (box.y0 - area_.y0) / kBlockPx * kBlockPx; by <= box.y1;
         by += kBlockPx) {
      for (int bx = area_.x0 + (box.x0 - area_.x0) / kBlockPx * kBlockPx; bx <= box.x1;
           bx += kBlockPx) {
        const PixelRect block{std::max(bx, box.x0), std::min(bx + kBlockPx - 1, box.x1),
                              std::max(by, box.y0), std::min(by + kBlockPx - 1, box.y1)};
        const BlockClass c = ClassifyBlock(t, sc_.subpixel_bits, bounds_, block);
        if (c.reject) continue;
        rect.full = c.full;
        OpaqueIn(block, rect);
      }
    }
  }

  void Transparent(std::uint32_t i, ListCounts& counts) {
    const ABufferTriangle& tri = tris_[i];
    const RasterTriangle& t = *tri.triangle;
    if (!Touches(t)) return;
    if (!float_depth_) {
      ForEachCoveredPixel(c_, area_, t, s_, [&](int px, int py, std::uint64_t mask) {
        const Fragment f = FrontFragment(tri, px, py, mask);
        if (f.coverage != 0) Append(f, px, py, counts);
      });
      return;
    }
    const int x0 = std::max(t.px_min, area_.x0), x1 = std::min(t.px_max, area_.x1);
    const int y0 = std::max(t.py_min, area_.y0), y1 = std::min(t.py_max, area_.y1);
    if (BehindOpaque(t, PixelRect{x0, x1, y0, y1})) return;
    FrontBlock block;
    block.triangle = &t;
    block.offsets = c_.offsets;
    block.opaque_row_stride = static_cast<std::size_t>(area_.width()) * samples_;
    block.full_mask = c_.full_mask;
    block.subpixel_bits = sc_.subpixel_bits;
    block.reversed = reversed_;
    if ((x1 - x0 + 1) * (y1 - y0 + 1) <= kFrontBlockPixels) {
      // A small triangle (glass's cover tens of pixels): its box in one
      // call, where the block descent would classify and run up to four.
      RunBlock(i, block, x0, x1, y0, y1, counts);
      return;
    }
    for (int by = area_.y0 + (y0 - area_.y0) / kBlockPx * kBlockPx; by <= y1; by += kBlockPx) {
      for (int bx = area_.x0 + (x0 - area_.x0) / kBlockPx * kBlockPx; bx <= x1; bx += kBlockPx) {
        const PixelRect rect{std::max(bx, x0), std::min(bx + kBlockPx - 1, x1), std::max(by, y0),
                             std::min(by + kBlockPx - 1, y1)};
        const BlockClass c = ClassifyBlock(t, sc_.subpixel_bits, bounds_, rect);
        if (c.reject) continue;
        block.full = c.full;
        RunBlock(i, block, rect.x0, rect.x1, rect.y0, rect.y1, counts);
      }
    }
  }

  // Phase 3 for one pixel: its list settled, then ABufferRun's fragments
  // and insertions in its order, from the pixel's distinct owners (in the
  // order of their first sample, with their samples) gathered in one pass,
  // instead of a look-up of the surface per sample and fragment.
  void OpaqueFragments(int px, int py, ListCounts& counts) {
    PixelList& list = List(px, py);
    if (list.arrival_order) {
      SettleList(sc_.format, c_.budget, c_.full_mask, list, s_.replay.data(),
                 distinct_surfaces_);
    }
    const std::size_t base = SampleBase(px, py);
    const std::uint32_t* owner = s_.owner.data() + base;
    std::uint32_t ids[kMaxFragmentSamples];
    std::uint64_t samples[kMaxFragmentSamples];
    int n = 0;
    // Most pixels have one owner at every sample (or none): one compare
    // per sample, without a branch, instead of the search for each.
    std::uint32_t differ = 0;
    for (int s = 1; s < samples_; ++s) differ |= owner[s] ^ owner[0];
    if (differ == 0) {
      if (owner[0] != kNoHit) {
        ids[0] = owner[0];
        samples[0] = c_.full_mask;
        n = 1;
      }
    } else {
      for (int s = 0; s < samples_; ++s) {
        const std::uint32_t o = owner[s];
        if (o == kNoHit) continue;
        int j = n - 1;  // most often the previous sample's owner
        while (j >= 0 && ids[j] != o) --j;
        if (j < 0) {
          j = n++;
          ids[j] = o;
          samples[j] = 0;
        }
        samples[j] |= std::uint64_t{1} << s;
      }
    }
    for (int j = 0; j < n; ++j) {
      if (samples[j] == 0) continue;  // in an earlier owner's fragment
      const ABufferTriangle& tri = tris_[ids[j]];
      Fragment f;
      f.mesh_id = tri.mesh_id;
      f.prim_id = tri.triangle->prim;
      f.coverage = samples[j];
      // Owners of the same surface: the fan pieces of a clipped triangle.
      for (int k = j + 1; k < n; ++k) {
        const ABufferTriangle& other = tris_[ids[k]];
        if (other.mesh_id != f.mesh_id || other.triangle->prim != f.prim_id) continue;
        f.coverage |= samples[k];
        samples[k] = 0;
      }
      const int first = std::countr_zero(f.coverage);
      f.depth = f.depth_far = s_.depth[base + first];
      for (std::uint64_t m = f.coverage & (f.coverage - 1); m != 0; m &= m - 1) {
        const float d = s_.depth[base + std::countr_zero(m)];
        if (Closer(sc_.format, d, f.depth)) f.depth = d;
        if (Closer(sc_.format, f.depth_far, d)) f.depth_far = d;
      }
      StoreBary(*tri.triangle, PointOf(sc_, px, py, first), f);
      if (list.count == 0 && c_.budget >= 1) {
        // InsertFragment into an empty list: the fragment alone, nothing to
        // merge, sort, cull or overflow (an opaque scene's usual case).
        ++counts.insertions;
        list.slots[list.count++] = f;
        continue;
      }
      // Its surface is in no fragment of the list: the list's are
      // transparent (other instances: opacity is per instance) or this
      // pixel's earlier opaque ones (other surfaces: merged above).
      InsertNewSurface(sc_.format, c_.budget, c_.full_mask, f, list, counts);
    }
    if (c_.opaque != nullptr) WriteOpaque(px, py, base);
  }

 private:
  // Whether every sample of `box` (inside the area) holds an opaque depth
  // strictly closer than any depth triangle t can have there: then no
  // sample is in front and the triangle adds nothing. The bound is the
  // block test's (NearestBlockDepth: the plane's extremes over the samples'
  // box, less a margin for the per-sample rounding); the opaque side is the
  // farthest opaque depth per 8x8 block of the area, computed once per
  // sub-tile after phase 1. On glass the shells' far sides behind the
  // opaque sphere end here.
  bool BehindOpaque(const RasterTriangle& t, const PixelRect& box) {
    if (!farthest_ready_) FarthestOpaquePerBlock();
    const int bx0 = (box.x0 - area_.x0) / kBlockPx, bx1 = (box.x1 - area_.x0) / kBlockPx;
    const int by0 = (box.y0 - area_.y0) / kBlockPx, by1 = (box.y1 - area_.y0) / kBlockPx;
    float farthest = farthest_opaque_[by0 * kSubTileBlocks + bx0];
    bool any_nan = false;
    for (int by = by0; by <= by1; ++by) {
      for (int bx = bx0; bx <= bx1; ++bx) {
        const float f = farthest_opaque_[by * kSubTileBlocks + bx];
        any_nan |= f != f;
        if (Closer(sc_.format, farthest, f)) farthest = f;
      }
    }
    if (any_nan) return false;
    const float nearest = NearestBlockDepth(t, sc_.subpixel_bits, bounds_, box, sc_.format);
    return Closer(sc_.format, farthest, nearest);
  }

  // farthest_opaque_ for every block of the area (NaN where a sample is).
  void FarthestOpaquePerBlock() {
    farthest_ready_ = true;
    for (int by = 0; by * kBlockPx < area_.height(); ++by) {
      for (int bx = 0; bx * kBlockPx < area_.width(); ++bx) {
        const int px0 = area_.x0 + bx * kBlockPx, px1 = std::min(px0 + kBlockPx - 1, area_.x1);
        const int py0 = area_.y0 + by * kBlockPx, py1 = std::min(py0 + kBlockPx - 1, area_.y1);
        const std::size_t n = static_cast<std::size_t>(px1 - px0 + 1) * samples_;
        FarthestLanes lanes(s_.depth[SampleBase(px0, py0)]);
        for (int py = py0; py <= py1; ++py) {
          const float* row = s_.depth.data() + SampleBase(px0, py);
          if (reversed_) {
            lanes.Add<true>(row, n);
          } else {
            lanes.Add<false>(row, n);
          }
        }
        const bool any_nan = lanes.any_nan != 0;
        const float farthest = reversed_ ? lanes.Farthest<true>() : lanes.Farthest<false>();
        farthest_opaque_[by * kSubTileBlocks + bx] = any_nan ? std::nanf("") : farthest;
      }
    }
  }

  // The fused kernel over pixels [x0, x1] × [y0, y1] of transparent
  // triangle i, then a fragment per pixel with front samples: built in its
  // list slot when the kernel decided every sample, else by the scalar fold.
  // The barycentrics are computed per fragment as it is written: batched in
  // double lanes (a kernel pass after this one's) they cost 3-5% more tile
  // CPU on glass, because the divisions here overlap the cache misses of the
  // list writes anyway.
  void RunBlock(std::uint32_t i, FrontBlock& block, int x0, int x1, int y0, int y1,
                ListCounts& counts) {
    block.x0 = x0;
    block.x1 = x1;
    block.y0 = y0;
    block.y1 = y1;
    block.opaque = s_.depth.data() + SampleBase(x0, y0);
    FrontPixel* pixels = s_.front_pixels.data();
    const int n = c_.depth.front_block(block, pixels);
    if (n == 0) return;
    // The surface's ids and alpha read once, not once per fragment.
    const ABufferTriangle& tri = tris_[i];
    const Fragment surface = SurfaceOf(tri);
    for (int k = 0; k < n; ++k) {
      const FrontPixel& p = pixels[k];
      const FrontSamples& front = p.front;
      // Zero depths (+0 and -0 compare equal, and the scalar fold keeps the
      // first) and undecided samples take the scalar loop.
      if (front.undecided == 0 && (front.front == 0 || (front.nearest != 0.0f &&
                                                        front.farthest != 0.0f))) {
        if (front.front == 0) continue;
        PixelList& list = List(p.px, p.py);
        if (list.arrival_order && list.count < c_.budget) {
          ++counts.insertions;
          WriteFragment(surface, *tri.triangle, p, list.slots[list.count++]);
          continue;
        }
        Fragment f;
        WriteFragment(surface, *tri.triangle, p, f);
        Append(f, p.px, p.py, counts);
        continue;
      }
      c_.depth.depths(PixelOf(i, p.px, p.py, p.mask), s_.lane_depths.data());
      const Fragment f = FrontFragment(tri, p.px, p.py, p.mask);
      if (f.coverage != 0) Append(f, p.px, p.py, counts);
    }
  }

  // The fragment of a pixel whose samples the kernel decided: what
  // FrontFragment folds (PerspectiveBary's operations for the two
  // barycentrics kept, at the lowest front sample), every field written
  // once, the surface's from the copy RunBlock read once.
  void WriteFragment(const Fragment& surface, const RasterTriangle& t, const FrontPixel& p,
                     Fragment& f) const {
    f.depth = p.front.nearest;
    f.depth_far = p.front.farthest;
    f.mesh_id = surface.mesh_id;
    f.prim_id = surface.prim_id;
    f.coverage = p.front.front;
    f.alpha = surface.alpha;
    f.merged = 0;
    StoreBary(t, PointOf(sc_, p.px, p.py, std::countr_zero(p.front.front)), f);
  }

  // The fused opaque kernel over the pixels `r` of the area.
  void OpaqueIn(const PixelRect& r, OpaqueRect& rect) {
    rect.x0 = r.x0;
    rect.x1 = r.x1;
    rect.y0 = r.y0;
    rect.y1 = r.y1;
    const std::size_t base = SampleBase(r.x0, r.y0);
    rect.depth = s_.depth.data() + base;
    rect.owner = s_.owner.data() + base;
    c_.depth.opaque_rect(rect);
  }

  void Append(const Fragment& f, int px, int py, ListCounts& counts) {
    AppendFragment(sc_.format, c_.budget, c_.full_mask, f, List(px, py), counts,
                   s_.replay.data());
  }

  SampleBounds bounds_;  // the pattern's extremes, for the block descent
  bool distinct_surfaces_;
  static constexpr int kSubTileBlocks = kABufferSubTilePx / kBlockPx;  // per row
  static_assert(kABufferSubTilePx % kBlockPx == 0, "sub-tiles are whole blocks");
  bool farthest_ready_ = false;  // farthest_opaque_ computed (phase 1 is over)
  std::array<float, kSubTileBlocks * kSubTileBlocks> farthest_opaque_{};
};

// The sub-tile's per-sample opaque depth and owner cleared.
void ClearSamples(const ABufferContext& context, const TileRect& area, ABufferScratch& s) {
  const std::size_t samples =
      static_cast<std::size_t>(area.width()) * area.height() * context.sample->sample_x->size();
  std::fill_n(s.depth.begin(), samples + kDepthLanePad, ClearDepth(context.sample->format));
  std::fill_n(s.owner.begin(), samples + kDepthLanePad, kNoHit);
}

// How many triangles ahead of the one running the opaque and transparent
// phases prefetch (the transparent phase's on glass at 16 samples: tile CPU
// 830-965 ms without, 681-812 ms with it, runs alternated under load).
constexpr std::size_t kPrefetchAhead = 4;

// Asks for all of a set-up triangle's cache lines (set-up triangles lie
// wherever their chunk put them, so each is a miss): phase 1 reads its edges
// and depth plane, phase 3 its 1/w and barycentrics, after the sub-tile's
// other triangles (a few hundred of them, which stay in L2 meanwhile).
void PrefetchTriangle(const RasterTriangle* t) {
  const auto* bytes = reinterpret_cast<const char*>(t);
  for (std::size_t at = 0; at < sizeof(RasterTriangle); at += 64) PrefetchLine(bytes + at);
  PrefetchLine(bytes + sizeof(RasterTriangle) - 1);
}

// The tile's triangles by the sub-tiles their boxes touch (columns × rows of
// kABufferSubTilePx, row-major): lists [0, parts) hold the opaque ones,
// [parts, 2 parts) the transparent ones, each in submission order. One read
// of each triangle's box per tile (most often a cache miss), not one per
// sub-tile.
struct SubTileSort {
  // The pixels of the boxes inside the tile, summed: a triangle adds at
  // most one fragment to each of them.
  std::size_t box_pixels = 0;
  // Whether two transparent triangles are of one surface (the fan pieces
  // of a clipped triangle: setup emits them one after another and the bin
  // keeps their order, so they are neighbours in the tile's list).
  bool repeated_surfaces = false;
};
// How many triangles ahead SortIntoSubTiles prefetches the box of.
constexpr std::uint32_t kSortAhead = 8;

SubTileSort SortIntoSubTiles(const std::vector<ABufferTriangle>& triangles, const TileRect& tile,
                             int columns, int rows,
                             std::vector<std::vector<std::uint32_t>>& lists) {
  constexpr int kSub = kABufferSubTilePx;
  const std::size_t parts = static_cast<std::size_t>(columns) * rows;
  if (lists.size() < 2 * parts) lists.resize(2 * parts);
  for (std::vector<std::uint32_t>& list : lists) list.clear();
  SubTileSort out;
  for (std::uint32_t i = 0; i < triangles.size(); ++i) {
    if (i + kSortAhead < triangles.size()) {
      PrefetchLine(&triangles[i + kSortAhead].triangle->px_min);
    }
    const RasterTriangle& t = *triangles[i].triangle;
    if (i > 0 && triangles[i].alpha < 1.0f && triangles[i].mesh_id == triangles[i - 1].mesh_id &&
        t.prim == triangles[i - 1].triangle->prim) {
      out.repeated_surfaces = true;
    }
    const int x0 = std::max(t.px_min, tile.x0), x1 = std::min(t.px_max, tile.x1);
    const int y0 = std::max(t.py_min, tile.y0), y1 = std::min(t.py_max, tile.y1);
    if (x0 > x1 || y0 > y1) continue;
    out.box_pixels += static_cast<std::size_t>(x1 - x0 + 1) * (y1 - y0 + 1);
    const std::size_t first = triangles[i].alpha >= 1.0f ? 0 : parts;
    for (int row = (y0 - tile.y0) / kSub; row <= (y1 - tile.y0) / kSub; ++row) {
      for (int column = (x0 - tile.x0) / kSub; column <= (x1 - tile.x0) / kSub; ++column) {
        lists[first + static_cast<std::size_t>(row) * columns + column].push_back(i);
      }
    }
  }
  return out;
}

// The working set of a run over `pixels` lists (ABufferTileResult's
// pool_bytes): their slots and the sample buffers.
std::size_t WorkingSetBytes(std::size_t pixels, const ABufferScratch& s) {
  return pixels * s.replay.size() * sizeof(Fragment) +
         s.depth.size() * (sizeof(float) + sizeof(std::uint32_t));
}

// The sub-tile's lists emptied, each in arrival order (its slots stay).
void ResetLists(std::size_t pixels, ABufferScratch& s) {
  for (std::size_t p = 0; p < pixels; ++p) {
    PixelList& list = s.lists[p];
    list.count = 0;
    list.approximated = false;
    list.arrival_order = true;
  }
}

// The finished lists of row py of the sub-tile `area` (its lists in
// scratch.lists) written to the tile's fragments at out + written, with
// their counts, flags and the run's start: while the row's lists are still in the
// L1 cache, instead of a second pass over the whole tile's pool.
void EmitRow(const ABufferContext& context, const TileRect& tile, const TileRect& area, int py,
             const ABufferScratch& s, Fragment* out, std::size_t& written,
             ABufferTileResult& result) {
  const PixelList* lists = s.lists.data() + static_cast<std::size_t>(py - area.y0) * area.width();
  const std::size_t first =
      static_cast<std::size_t>(py - tile.y0) * tile.width() + (area.x0 - tile.x0);
  const int runs = (tile.width() + result.run_px - 1) / result.run_px;
  result.run_starts[static_cast<std::size_t>(py - tile.y0) * runs +
                    (area.x0 - tile.x0) / result.run_px] = static_cast<std::uint32_t>(written);
  for (int k = 0; k < area.width(); ++k) {
    const PixelList& list = lists[k];
    const auto count = static_cast<std::size_t>(list.count);
    result.counts[first + k] = static_cast<std::uint32_t>(count);
    std::copy_n(list.slots, count, out + written);
    written += count;
  }
  ListFlags(context, lists, area.width(), result.approximated.data() + first);
}

}  // namespace

void AdviseHugePages(const void* data, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
  constexpr std::uintptr_t kHugePage = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t first = (begin + kHugePage - 1) / kHugePage * kHugePage;
  const std::uintptr_t last = (begin + bytes) / kHugePage * kHugePage;
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

void FragmentArena::Free::operator()(Fragment* p) const { std::free(p); }

Fragment* FragmentArena::Reserve(std::size_t n) {
  // 2^20 fragments (40 MiB of address space, touched only as filled) hold
  // a few hundred tiles of ordinary depth complexity.
  constexpr std::size_t kChunk = std::size_t{1} << 20;
  while (current_ < chunks_.size() &&
         chunks_[current_].capacity - chunks_[current_].size < n) {
    ++current_;
  }
  if (current_ == chunks_.size()) {
    Chunk& chunk = chunks_.emplace_back();
    chunk.capacity = std::max(kChunk, n);
    chunk.data.reset(static_cast<Fragment*>(std::malloc(chunk.capacity * sizeof(Fragment))));
    if (!chunk.data) throw std::bad_alloc();
    AdviseHugePages(chunk.data.get(), chunk.capacity * sizeof(Fragment));
  }
  return chunks_[current_].data.get() + chunks_[current_].size;
}

void PrepareScratch(const ABufferContext& context, std::size_t pixels, ABufferScratch& s) {
  const std::size_t samples = pixels * context.sample->sample_x->size();
  s.depth.assign(samples + kDepthLanePad, ClearDepth(context.sample->format));
  s.owner.assign(samples + kDepthLanePad, kNoHit);
  s.lane_depths.resize(MaskTable::kPadded);
  const std::size_t slots = static_cast<std::size_t>(context.budget) + 1;
  if (s.pool.size() < pixels * slots) s.pool.resize(pixels * slots);
  s.replay.resize(slots);
  s.lists.assign(pixels, PixelList{});
  for (std::size_t p = 0; p < pixels; ++p) s.lists[p].slots = s.pool.data() + p * slots;
  s.masks.resize(kBlockPx);
}

void ListFlags(const ABufferContext& context, const PixelList* lists, int count,
               std::uint8_t* flags) {
  for (int k = 0; k < count; ++k) flags[k] = lists[k].approximated ? kListApproximated : 0;
  if (!context.exact_order) return;
  context.depth.crossing_row({lists, count, static_cast<int>(context.sample->sample_x->size()),
                              context.sample->format == DepthFormat::kF32Reversed, flags});
}

void CopyOutLists(const ABufferContext& context, const TileRect& tile, ABufferScratch& scratch,
                  ABufferTileResult& result) {
  const std::size_t pixels = static_cast<std::size_t>(tile.width()) * tile.height();
  result.counts.resize(pixels);
  result.approximated.resize(pixels);
  result.run_px = tile.width();  // a row is one run
  result.run_starts.resize(static_cast<std::size_t>(tile.height()));
  std::size_t total = 0;
  for (std::size_t p = 0; p < pixels; ++p) {
    const PixelList& list = scratch.lists[p];
    if (p % tile.width() == 0) {
      result.run_starts[p / tile.width()] = static_cast<std::uint32_t>(total);
    }
    result.counts[p] = static_cast<std::uint32_t>(list.count);
    total += static_cast<std::size_t>(list.count);
  }
  ListFlags(context, scratch.lists.data(), static_cast<int>(pixels), result.approximated.data());
  Fragment* out = scratch.arena.Reserve(total);
  result.fragments = out;
  for (std::size_t p = 0; p < pixels; ++p) {
    const PixelList& list = scratch.lists[p];
    out = std::copy_n(list.slots, list.count, out);
  }
  scratch.arena.Commit(total);
  result.pool_bytes = WorkingSetBytes(pixels, scratch);
}

void RasterizeABufferTile(const ABufferContext& context,
                          const std::vector<ABufferTriangle>& triangles, ABufferScratch& scratch,
                          ABufferTileResult& result) {
  const TileRect tile{result.x0, result.y0, result.x1, result.y1};
  constexpr int kSub = kABufferSubTilePx;
  const auto sub_pixels = static_cast<std::size_t>(kSub) * kSub;
  PrepareScratch(context, sub_pixels, scratch);
  scratch.front_pixels.resize(kFrontBlockPixels);
  const int columns = (tile.width() + kSub - 1) / kSub;
  const int rows = (tile.height() + kSub - 1) / kSub;
  const SubTileSort sorted =
      SortIntoSubTiles(triangles, tile, columns, rows, scratch.sub_tile_triangles);
  const std::size_t pixels = static_cast<std::size_t>(tile.width()) * tile.height();
  result.counts.resize(pixels);
  result.approximated.resize(pixels);
  result.run_px = kSub;
  result.run_starts.resize(static_cast<std::size_t>(tile.height()) * columns);
  // No list ends longer than the budget, nor holds more fragments than the
  // boxes that cover its pixel.
  Fragment* out = scratch.arena.Reserve(
      std::min(sorted.box_pixels, pixels * static_cast<std::size_t>(context.budget)));
  result.fragments = out;
  std::size_t written = 0;
  const std::size_t parts = static_cast<std::size_t>(columns) * rows;
  for (int row = 0; row < rows; ++row) {
    for (int column = 0; column < columns; ++column) {
      const int x0 = tile.x0 + column * kSub, y0 = tile.y0 + row * kSub;
      const TileRect area{x0, y0, std::min(x0 + kSub - 1, tile.x1),
                          std::min(y0 + kSub - 1, tile.y1)};
      ClearSamples(context, area, scratch);
      ResetLists(static_cast<std::size_t>(area.width()) * area.height(), scratch);
      FastRun run(context, triangles, scratch, area, !sorted.repeated_surfaces);
      // RunPhases over the sub-tile's triangles: the same phases in the
      // same order, without the ones that miss it.
      const std::size_t part = static_cast<std::size_t>(row) * columns + column;
      const std::vector<std::uint32_t>& opaque = scratch.sub_tile_triangles[part];
      for (std::size_t k = 0; k < opaque.size(); ++k) {
        if (k + kPrefetchAhead < opaque.size()) {
          PrefetchTriangle(triangles[opaque[k + kPrefetchAhead]].triangle);
        }
        run.Opaque(opaque[k]);
      }
      const std::vector<std::uint32_t>& transparent = scratch.sub_tile_triangles[parts + part];
      for (std::size_t k = 0; k < transparent.size(); ++k) {
        if (k + kPrefetchAhead < transparent.size()) {
          PrefetchTriangle(triangles[transparent[k + kPrefetchAhead]].triangle);
        }
        run.Transparent(transparent[k], result.list_counts);
      }
      for (int py = area.y0; py <= area.y1; ++py) {
        for (int px = area.x0; px <= area.x1; ++px) run.OpaqueFragments(px, py, result.list_counts);
        EmitRow(context, tile, area, py, scratch, out, written, result);
      }
    }
  }
  scratch.arena.Commit(written);
  result.pool_bytes = WorkingSetBytes(sub_pixels, scratch);
}

}  // namespace tessera::raster::detail
