// The A-buffer's tile stage, plainly (detail/abuffer_tile.h
// RasterizeABufferTileSimple): the oracle of the fast path. Three phases over
// the tile's bin, so that the result does not depend on submission order:
//  1. opaque triangles: per-sample depth test (strict, so ties keep the
//     earlier triangle, i.e. the lower mesh and primitive id), as the z-buffer;
//  2. transparent triangles: per pixel a fragment of the samples it covers in
//     front of the opaque surface there (per-sample depth resolution),
//     inserted into the pixel's list (merging one surface's pieces);
//  3. each pixel's opaque samples grouped by surface into opaque fragments,
//     inserted last; the lists are copied out.
// Coverage comes from the SIMD mask kernel per pixel row, after the tiled
// engine's 8x8 block descent (trivial reject / trivial accept).
#include <bit>
#include <cmath>
#include <cstdint>

#include "raster/detail/abuffer_tile.h"

namespace tessera::raster::detail {

namespace {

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

}  // namespace

void RasterizeABufferTileSimple(const ABufferContext& context,
                                const std::vector<ABufferTriangle>& triangles,
                                ABufferScratch& scratch, ABufferTileResult& result) {
  const TileRect tile{result.x0, result.y0, result.x1, result.y1};
  PrepareScratch(context, tile, static_cast<std::size_t>(tile.width()) * tile.height(), scratch);
  TileRun run(context, triangles, scratch, tile);
  for (std::uint32_t i = 0; i < triangles.size(); ++i) {
    if (triangles[i].alpha >= 1.0f) run.Opaque(i);
  }
  for (std::uint32_t i = 0; i < triangles.size(); ++i) {
    if (triangles[i].alpha < 1.0f) run.Transparent(i, result.list_counts);
  }
  for (int py = tile.y0; py <= tile.y1; ++py) {
    for (int px = tile.x0; px <= tile.x1; ++px) run.OpaqueFragments(px, py, result.list_counts);
  }
  CopyOutLists(tile, scratch, result);
}

}  // namespace tessera::raster::detail
