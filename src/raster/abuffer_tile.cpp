// The A-buffer's tile stage (detail/abuffer_tile.h). Three phases over the
// tile's bin, so that the result does not depend on submission order:
//  1. opaque triangles: per-sample depth test (strict, so ties keep the
//     earlier triangle, i.e. the lower mesh and primitive id), as the z-buffer;
//  2. transparent triangles: per pixel a fragment of the samples it covers in
//     front of the opaque surface there (per-sample depth resolution),
//     inserted into the pixel's list (merging one surface's pieces);
//  3. each pixel's opaque samples grouped by surface into opaque fragments,
//     inserted last; the lists are copied out.
// Coverage comes from the SIMD mask kernel per pixel row, after the tiled
// engine's 8x8 block descent (trivial reject / trivial accept).
#include "raster/detail/abuffer_tile.h"

#include <sys/mman.h>

#include <algorithm>
#include <cstdint>
#include <bit>
#include <cmath>

#include "raster/detail/fixed.h"
#include "raster/detail/tiled.h"

namespace tessera::raster::detail {

namespace {

struct TileRect {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
  int width() const { return x1 - x0 + 1; }
  int height() const { return y1 - y0 + 1; }
};

// Calls fn(px, py, mask) for every pixel of the tile the triangle covers at
// some sample, in row-major order within each 8x8 block.
template <typename Fn>
void ForEachCoveredPixel(const ABufferContext& context, const TileRect& tile,
                         const RasterTriangle& t, ABufferScratch& scratch, Fn fn) {
  const int x0 = std::max(t.px_min, tile.x0), x1 = std::min(t.px_max, tile.x1);
  const int y0 = std::max(t.py_min, tile.y0), y1 = std::min(t.py_max, tile.y1);
  if (x0 > x1 || y0 > y1) return;
  FillMaskTable(t, *context.sample, scratch.table);
  MaskRow row{&t, &scratch.table, context.sample->subpixel_bits, 0, -1, 0};
  for (int by = tile.y0 + (y0 - tile.y0) / kBlockPx * kBlockPx; by <= y1; by += kBlockPx) {
    for (int bx = tile.x0 + (x0 - tile.x0) / kBlockPx * kBlockPx; bx <= x1; bx += kBlockPx) {
      const int bx0 = std::max(bx, x0), bx1 = std::min(bx + kBlockPx - 1, x1);
      const int by0 = std::max(by, y0), by1 = std::min(by + kBlockPx - 1, y1);
      const BlockClass c = ClassifyBlock(t, *context.sample, bx0, bx1, by0, by1);
      if (c.reject) continue;
      for (int py = by0; py <= by1; ++py) {
        if (c.full) {
          for (int px = bx0; px <= bx1; ++px) fn(px, py, context.full_mask);
          continue;
        }
        row.x0 = bx0;
        row.x1 = bx1;
        row.py = py;
        context.kernel.run(row, scratch.masks.data());
        for (int px = bx0; px <= bx1; ++px) {
          if (const std::uint64_t m = scratch.masks[px - bx0]; m != 0) fn(px, py, m);
        }
      }
    }
  }
}

// Fixed-point position of sample s of pixel (px, py).
struct SamplePoint {
  std::int64_t x, y;
};
SamplePoint PointOf(const SampleContext& c, int px, int py, int s) {
  return {SampleToFixed(px, (*c.sample_x)[s], c.subpixel_bits),
          SampleToFixed(py, (*c.sample_y)[s], c.subpixel_bits)};
}

glm::dvec3 BaryAt(const RasterTriangle& t, const SamplePoint& p) {
  return PerspectiveBary(t, EvaluateEdge(t.edges[0], p.x, p.y), EvaluateEdge(t.edges[1], p.x, p.y),
                         EvaluateEdge(t.edges[2], p.x, p.y));
}

class TileRun {
 public:
  TileRun(const ABufferContext& context, const std::vector<ABufferTriangle>& triangles,
          ABufferScratch& scratch, const TileRect& tile)
      : c_(context),
        sc_(*context.sample),
        tris_(triangles),
        s_(scratch),
        tile_(tile),
        samples_(static_cast<int>(sc_.sample_x->size())),
        unit_(std::ldexp(1.0, -sc_.subpixel_bits)),
        float_depth_(sc_.format == DepthFormat::kF32 || sc_.format == DepthFormat::kF32Reversed),
        reversed_(sc_.format == DepthFormat::kF32Reversed) {}

  void Opaque(std::uint32_t i) {
    const RasterTriangle& t = *tris_[i].triangle;
    if (float_depth_) {
      DepthPixel pixel{&t.depth, c_.offsets, 0, 0, 0, reversed_, i};
      ForEachCoveredPixel(c_, tile_, t, s_, [&](int px, int py, std::uint64_t mask) {
        const std::size_t base = SampleBase(px, py);
        pixel.px = px;
        pixel.py = py;
        pixel.mask = mask;
        c_.depth.test(pixel, s_.depth.data() + base, s_.owner.data() + base);
      });
      return;
    }
    ForEachCoveredPixel(c_, tile_, t, s_, [&](int px, int py, std::uint64_t mask) {
      const std::size_t base = SampleBase(px, py);
      for (std::uint64_t m = mask; m != 0; m &= m - 1) {
        const int s = std::countr_zero(m);
        const SamplePoint p = PointOf(sc_, px, py, s);
        const float d = Depth(t, p);
        if (!Closer(sc_.format, d, s_.depth[base + s])) continue;
        s_.depth[base + s] = d;
        s_.owner[base + s] = i;
      }
    });
  }

  void Transparent(std::uint32_t i, ListCounts& counts) {
    const ABufferTriangle& tri = tris_[i];
    const RasterTriangle& t = *tri.triangle;
    DepthPixel pixel{&t.depth, c_.offsets, 0, 0, 0, reversed_, i};
    ForEachCoveredPixel(c_, tile_, t, s_, [&](int px, int py, std::uint64_t mask) {
      const std::size_t base = SampleBase(px, py);
      if (float_depth_) {
        pixel.px = px;
        pixel.py = py;
        pixel.mask = mask;
        c_.depth.depths(pixel, s_.lane_depths.data());
      }
      Fragment f;
      f.mesh_id = tri.mesh_id;
      f.prim_id = t.prim;
      f.alpha = tri.alpha;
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
      if (f.coverage == 0) return;
      InsertFragment(sc_.format, c_.budget, c_.full_mask, f, List(px, py), counts);
    });
  }

  // Phase 3 for one pixel: its opaque samples as one fragment per surface.
  void OpaqueFragments(int px, int py, ListCounts& counts) {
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
      InsertFragment(sc_.format, c_.budget, c_.full_mask, f, List(px, py), counts);
    }
    if (c_.opaque != nullptr) WriteOpaque(px, py, base);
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

 private:
  std::size_t SampleBase(int px, int py) const {
    return (static_cast<std::size_t>(py - tile_.y0) * tile_.width() + (px - tile_.x0)) * samples_;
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
  TileRect tile_;
  int samples_;
  double unit_;       // pixels per sub-pixel unit
  bool float_depth_;  // f32 formats store the float of d, no quantization
  bool reversed_;
};

void PrepareScratch(const ABufferContext& context, const TileRect& tile, ABufferScratch& s) {
  const std::size_t pixels = static_cast<std::size_t>(tile.width()) * tile.height();
  const std::size_t samples = pixels * context.sample->sample_x->size();
  s.depth.assign(samples + kDepthLanePad, ClearDepth(context.sample->format));
  s.owner.assign(samples + kDepthLanePad, kNoHit);
  s.lane_depths.resize(MaskTable::kPadded);
  const std::size_t slots = static_cast<std::size_t>(context.budget) + 1;
  if (s.pool.size() < pixels * slots) s.pool.resize(pixels * slots);
  s.lists.assign(pixels, PixelList{});
  for (std::size_t p = 0; p < pixels; ++p) s.lists[p].slots = s.pool.data() + p * slots;
  s.masks.resize(kBlockPx);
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
  if (chunks_.empty() || chunks_.back().capacity() - chunks_.back().size() < n) {
    std::vector<Fragment>& chunk = chunks_.emplace_back();
    chunk.reserve(std::max(kChunk, n));
    AdviseHugePages(chunk.data(), chunk.capacity() * sizeof(Fragment));
  }
  return chunks_.back().data() + chunks_.back().size();
}

void RasterizeABufferTile(const ABufferContext& context,
                          const std::vector<ABufferTriangle>& triangles, ABufferScratch& scratch,
                          ABufferTileResult& result) {
  const TileRect tile{result.x0, result.y0, result.x1, result.y1};
  PrepareScratch(context, tile, scratch);
  TileRun run(context, triangles, scratch, tile);
  for (std::uint32_t i = 0; i < triangles.size(); ++i) {
    if (triangles[i].alpha >= 1.0f) run.Opaque(i);
  }
  for (std::uint32_t i = 0; i < triangles.size(); ++i) {
    if (triangles[i].alpha < 1.0f) run.Transparent(i, result.list_counts);
  }
  const std::size_t pixels = static_cast<std::size_t>(tile.width()) * tile.height();
  result.counts.assign(pixels, 0);
  result.approximated.assign(pixels, 0);
  std::size_t total = 0;
  for (int py = tile.y0; py <= tile.y1; ++py) {
    for (int px = tile.x0; px <= tile.x1; ++px) {
      run.OpaqueFragments(px, py, result.list_counts);
      const PixelList& list = run.List(px, py);
      const std::size_t p = static_cast<std::size_t>(py - tile.y0) * tile.width() + (px - tile.x0);
      result.counts[p] = static_cast<std::uint32_t>(list.count);
      result.approximated[p] = list.approximated ? 1 : 0;
      total += static_cast<std::size_t>(list.count);
    }
  }
  result.fragments = scratch.arena.Reserve(total);
  for (std::size_t p = 0; p < pixels; ++p) {
    const PixelList& list = scratch.lists[p];
    scratch.arena.Append(list.slots, static_cast<std::size_t>(list.count));
  }
  result.pool_bytes = scratch.pool.size() * sizeof(Fragment) +
                      scratch.depth.size() * (sizeof(float) + sizeof(std::uint32_t));
}

}  // namespace tessera::raster::detail
