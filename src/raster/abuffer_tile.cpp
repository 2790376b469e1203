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
#include <bit>
#include <cmath>
#include <cstdint>

namespace tessera::raster::detail {

namespace {

class FastRun {
 public:
  // `area` is the sub-tile of `tile` whose samples are in the scratch.
  FastRun(const ABufferContext& context, const std::vector<ABufferTriangle>& triangles,
          ABufferScratch& scratch, const TileRect& tile, const TileRect& area)
      : c_(context),
        sc_(*context.sample),
        tris_(triangles),
        s_(scratch),
        tile_(tile),
        area_(area),
        samples_(static_cast<int>(sc_.sample_x->size())),
        unit_(std::ldexp(1.0, -sc_.subpixel_bits)),
        float_depth_(sc_.format == DepthFormat::kF32 || sc_.format == DepthFormat::kF32Reversed),
        reversed_(sc_.format == DepthFormat::kF32Reversed) {}

  bool Touches(const RasterTriangle& t) const {
    return t.px_min <= area_.x1 && t.px_max >= area_.x0 && t.py_min <= area_.y1 &&
           t.py_max >= area_.y0;
  }

  void Opaque(std::uint32_t i) {
    const RasterTriangle& t = *tris_[i].triangle;
    if (!Touches(t)) return;
    if (float_depth_) {
      DepthPixel pixel{&t.depth, c_.offsets, 0, 0, 0, reversed_, i};
      ForEachCoveredPixel(c_, area_, t, s_, [&](int px, int py, std::uint64_t mask) {
        const std::size_t base = SampleBase(px, py);
        pixel.px = px;
        pixel.py = py;
        pixel.mask = mask;
        c_.depth.test(pixel, s_.depth.data() + base, s_.owner.data() + base);
      });
      return;
    }
    ForEachCoveredPixel(c_, area_, t, s_, [&](int px, int py, std::uint64_t mask) {
      const std::size_t base = SampleBase(px, py);
      for (std::uint64_t m = mask; m != 0; m &= m - 1) {
        const int s = std::countr_zero(m);
        const float d = Depth(t, PointOf(sc_, px, py, s));
        if (!Closer(sc_.format, d, s_.depth[base + s])) continue;
        s_.depth[base + s] = d;
        s_.owner[base + s] = i;
      }
    });
  }

  void Transparent(std::uint32_t i, ListCounts& counts) {
    const ABufferTriangle& tri = tris_[i];
    const RasterTriangle& t = *tri.triangle;
    if (!Touches(t)) return;
    DepthPixel pixel{&t.depth, c_.offsets, 0, 0, 0, reversed_, i};
    ForEachCoveredPixel(c_, area_, t, s_, [&](int px, int py, std::uint64_t mask) {
      const std::size_t base = SampleBase(px, py);
      Fragment f;
      f.mesh_id = tri.mesh_id;
      f.prim_id = t.prim;
      f.alpha = tri.alpha;
      if (float_depth_) {
        pixel.px = px;
        pixel.py = py;
        pixel.mask = mask;
        FrontSamples front;
        c_.depth.front(pixel, s_.depth.data() + base, front);
        // Zero depths (+0 and -0 compare equal, and the scalar fold keeps
        // the first) and undecided samples take the scalar loop.
        if (front.undecided == 0 && front.nearest != 0.0f && front.farthest != 0.0f) {
          if (front.front == 0) return;
          const glm::dvec3 b = BaryAt(t, PointOf(sc_, px, py, std::countr_zero(front.front)));
          f.b1 = static_cast<float>(b.y);
          f.b2 = static_cast<float>(b.z);
          f.depth = front.nearest;
          f.depth_far = front.farthest;
          f.coverage = front.front;
          Append(f, px, py, counts);
          return;
        }
        c_.depth.depths(pixel, s_.lane_depths.data());
      }
      for (std::uint64_t m = mask; m != 0; m &= m - 1) {
        const int s = std::countr_zero(m);
        const SamplePoint p = PointOf(sc_, px, py, s);
        const float d = float_depth_ ? s_.lane_depths[s] : Depth(t, p);
        if (!InFront(d, tri, base + s)) continue;
        if (f.coverage == 0) {
          const glm::dvec3 b = BaryAt(t, p);
          f.b1 = static_cast<float>(b.y);
          f.b2 = static_cast<float>(b.z);
          f.depth = f.depth_far = d;
        } else {
          if (Closer(sc_.format, d, f.depth)) f.depth = d;
          if (Closer(sc_.format, f.depth_far, d)) f.depth_far = d;
        }
        f.coverage |= std::uint64_t{1} << s;
      }
      if (f.coverage != 0) Append(f, px, py, counts);
    });
  }

  // Phase 3 for one pixel: its list settled, then its opaque samples as one
  // fragment per surface.
  void OpaqueFragments(int px, int py, ListCounts& counts) {
    PixelList& list = List(px, py);
    if (list.arrival_order) {
      SettleList(sc_.format, c_.budget, c_.full_mask, list, s_.replay.data());
    }
    const std::size_t base = SampleBase(px, py);
    std::uint64_t left = 0;
    for (int s = 0; s < samples_; ++s) {
      if (s_.owner[base + s] != kNoHit) left |= std::uint64_t{1} << s;
    }
    while (left != 0) {
      const int first = std::countr_zero(left);
      const ABufferTriangle& tri = tris_[s_.owner[base + first]];
      Fragment f;
      f.mesh_id = tri.mesh_id;
      f.prim_id = tri.triangle->prim;
      f.depth = f.depth_far = s_.depth[base + first];
      const glm::dvec3 b = BaryAt(*tri.triangle, PointOf(sc_, px, py, first));
      f.b1 = static_cast<float>(b.y);
      f.b2 = static_cast<float>(b.z);
      for (std::uint64_t m = left; m != 0; m &= m - 1) {
        const int s = std::countr_zero(m);
        const ABufferTriangle& other = tris_[s_.owner[base + s]];
        if (other.mesh_id != f.mesh_id || other.triangle->prim != f.prim_id) continue;
        const float d = s_.depth[base + s];
        if (Closer(sc_.format, d, f.depth)) f.depth = d;
        if (Closer(sc_.format, f.depth_far, d)) f.depth_far = d;
        f.coverage |= std::uint64_t{1} << s;
      }
      left &= ~f.coverage;
      InsertFragment(sc_.format, c_.budget, c_.full_mask, f, list, counts);
    }
    if (c_.opaque != nullptr) WriteOpaque(px, py, base);
  }

 private:
  void Append(const Fragment& f, int px, int py, ListCounts& counts) {
    AppendFragment(sc_.format, c_.budget, c_.full_mask, f, List(px, py), counts,
                   s_.replay.data());
  }

  // SampleDepth (tile.h) inline, the same operations: the sample in pixels
  // (an exact scaling by 2^-bits), the plane, the clamp, the stored value.
  float Depth(const RasterTriangle& t, const SamplePoint& p) const {
    const double d = std::clamp(
        t.depth.Evaluate(static_cast<double>(p.x) * unit_, static_cast<double>(p.y) * unit_), 0.0,
        1.0);
    return float_depth_ ? static_cast<float>(d) : StoreDepth(sc_.format, d);
  }

  PixelList& List(int px, int py) {
    return s_.lists[static_cast<std::size_t>(py - tile_.y0) * tile_.width() + (px - tile_.x0)];
  }

  std::size_t SampleBase(int px, int py) const {
    return (static_cast<std::size_t>(py - area_.y0) * area_.width() + (px - area_.x0)) * samples_;
  }

  // Whether a transparent sample at depth d lies in front of the opaque
  // surface there, in the fragment order (depth, then mesh and primitive).
  bool InFront(float d, const ABufferTriangle& tri, std::size_t index) const {
    const float opaque = s_.depth[index];
    if (Closer(sc_.format, d, opaque)) return true;
    if (Closer(sc_.format, opaque, d) || s_.owner[index] == kNoHit) return false;
    const ABufferTriangle& o = tris_[s_.owner[index]];
    if (tri.mesh_id != o.mesh_id) return tri.mesh_id < o.mesh_id;
    return tri.triangle->prim < o.triangle->prim;
  }

  void WriteOpaque(int px, int py, std::size_t base) const {
    VisibilityBuffer& vis = *c_.opaque;
    for (int s = 0; s < samples_; ++s) {
      const std::uint32_t o = s_.owner[base + s];
      if (o == kNoHit) continue;
      const std::size_t index = vis.Index(px, py, s);
      const RasterTriangle& t = *tris_[o].triangle;
      const glm::dvec3 b = BaryAt(t, PointOf(sc_, px, py, s));
      vis.depth[index] = s_.depth[base + s];
      vis.mesh_id[index] = tris_[o].mesh_id;
      vis.prim_id[index] = t.prim;
      vis.b1[index] = static_cast<float>(b.y);
      vis.b2[index] = static_cast<float>(b.z);
    }
  }

  const ABufferContext& c_;
  const SampleContext& sc_;
  const std::vector<ABufferTriangle>& tris_;
  ABufferScratch& s_;
  TileRect tile_;  // the lists' pixels
  TileRect area_;  // the samples' pixels
  int samples_;
  double unit_;       // pixels per sub-pixel unit
  bool float_depth_;  // f32 formats store the float of d, no quantization
  bool reversed_;
};

// The sub-tile's per-sample opaque depth and owner cleared.
void ClearSamples(const ABufferContext& context, const TileRect& area, ABufferScratch& s) {
  const std::size_t samples =
      static_cast<std::size_t>(area.width()) * area.height() * context.sample->sample_x->size();
  std::fill_n(s.depth.begin(), samples + kDepthLanePad, ClearDepth(context.sample->format));
  std::fill_n(s.owner.begin(), samples + kDepthLanePad, kNoHit);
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

Fragment* FragmentArena::Reserve(std::size_t n) {
  // 2^20 fragments (40 MiB of address space, touched only as filled) hold
  // a few hundred tiles of ordinary depth complexity.
  constexpr std::size_t kChunk = std::size_t{1} << 20;
  while (current_ < chunks_.size() &&
         chunks_[current_].capacity() - chunks_[current_].size() < n) {
    ++current_;
  }
  if (current_ == chunks_.size()) {
    std::vector<Fragment>& chunk = chunks_.emplace_back();
    chunk.reserve(std::max(kChunk, n));
    AdviseHugePages(chunk.data(), chunk.capacity() * sizeof(Fragment));
  }
  return chunks_[current_].data() + chunks_[current_].size();
}

void PrepareScratch(const ABufferContext& context, const TileRect& tile, std::size_t sample_pixels,
                    ABufferScratch& s) {
  const std::size_t pixels = static_cast<std::size_t>(tile.width()) * tile.height();
  const std::size_t samples = sample_pixels * context.sample->sample_x->size();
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

void CopyOutLists(const TileRect& tile, ABufferScratch& scratch, ABufferTileResult& result) {
  const std::size_t pixels = static_cast<std::size_t>(tile.width()) * tile.height();
  result.counts.assign(pixels, 0);
  result.approximated.assign(pixels, 0);
  std::size_t total = 0;
  for (std::size_t p = 0; p < pixels; ++p) {
    const PixelList& list = scratch.lists[p];
    result.counts[p] = static_cast<std::uint32_t>(list.count);
    result.approximated[p] = list.approximated ? 1 : 0;
    total += static_cast<std::size_t>(list.count);
  }
  result.fragments = scratch.arena.Reserve(total);
  for (std::size_t p = 0; p < pixels; ++p) {
    const PixelList& list = scratch.lists[p];
    scratch.arena.Append(list.slots, static_cast<std::size_t>(list.count));
  }
  result.pool_bytes = scratch.pool.size() * sizeof(Fragment) +
                      scratch.depth.size() * (sizeof(float) + sizeof(std::uint32_t));
}

void RasterizeABufferTile(const ABufferContext& context,
                          const std::vector<ABufferTriangle>& triangles, ABufferScratch& scratch,
                          ABufferTileResult& result) {
  const TileRect tile{result.x0, result.y0, result.x1, result.y1};
  constexpr int kSub = kABufferSubTilePx;
  PrepareScratch(context, tile, static_cast<std::size_t>(kSub) * kSub, scratch);
  for (PixelList& list : scratch.lists) list.arrival_order = true;
  for (int y0 = tile.y0; y0 <= tile.y1; y0 += kSub) {
    for (int x0 = tile.x0; x0 <= tile.x1; x0 += kSub) {
      const TileRect area{x0, y0, std::min(x0 + kSub - 1, tile.x1), std::min(y0 + kSub - 1, tile.y1)};
      ClearSamples(context, area, scratch);
      FastRun run(context, triangles, scratch, tile, area);
      for (std::uint32_t i = 0; i < triangles.size(); ++i) {
        if (triangles[i].alpha >= 1.0f) run.Opaque(i);
      }
      for (std::uint32_t i = 0; i < triangles.size(); ++i) {
        if (triangles[i].alpha < 1.0f) run.Transparent(i, result.list_counts);
      }
      for (int py = area.y0; py <= area.y1; ++py) {
        for (int px = area.x0; px <= area.x1; ++px) run.OpaqueFragments(px, py, result.list_counts);
      }
    }
  }
  CopyOutLists(tile, scratch, result);
}

}  // namespace tessera::raster::detail
