// The part of one tile's run that both A-buffer tile paths share
// (abuffer_tile.cpp's fast path, abuffer_tile_simple.cpp's plain oracle):
// the opaque phase, the scalar fold of a transparent fragment's samples, the
// opaque samples grouped into fragments and the per-sample indexing. All of
// it is the plain operations; the fast path's optimizations (sub-tile culling,
// arrival-order lists, the SIMD front test) stay in abuffer_tile.cpp, so the
// oracle depends on none of them.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

#include "raster/detail/abuffer_tile.h"

namespace tessera::raster::detail {

/// One tile's run over the pixels of `area`, whose lists and per-sample
/// depth and owner the scratch holds: the whole tile on the plain path, one
/// sub-tile on the fast path. The tile paths derive from it and add the
/// transparent phase.
class ABufferRun {
 public:
  ABufferRun(const ABufferContext& context, const std::vector<ABufferTriangle>& triangles,
             ABufferScratch& scratch, const TileRect& area)
      : c_(context),
        sc_(*context.sample),
        tris_(triangles),
        s_(scratch),
        area_(area),
        samples_(static_cast<int>(sc_.sample_x->size())),
        unit_(std::ldexp(1.0, -sc_.subpixel_bits)),
        float_depth_(sc_.format == DepthFormat::kF32 || sc_.format == DepthFormat::kF32Reversed),
        reversed_(sc_.format == DepthFormat::kF32Reversed) {}

  /// Phase 1 for opaque triangle i: the per-sample depth test (strict, so
  /// ties keep the earlier triangle) over the area's covered samples.
  void Opaque(std::uint32_t i) {
    const RasterTriangle& t = *tris_[i].triangle;
    if (float_depth_) {
      ForEachCoveredPixel(c_, area_, t, s_, [&](int px, int py, std::uint64_t mask) {
        const std::size_t base = SampleBase(px, py);
        c_.depth.test(PixelOf(i, px, py, mask), s_.depth.data() + base, s_.owner.data() + base);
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

  /// Phase 3 for one pixel of the area: its opaque samples inserted into its
  /// (sorted) list as one fragment per surface, and written to the optional
  /// opaque visibility.
  void OpaqueFragments(int px, int py, ListCounts& counts) {
    PixelList& list = List(px, py);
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

 protected:
  /// Transparent triangle `tri`'s fragment of pixel (px, py): its samples in
  /// `mask` that lie in front of the opaque surface, folded one by one
  /// (nearest and farthest depth, barycentrics at the first). For the f32
  /// formats the samples' depths must be in s_.lane_depths (DepthKernel's
  /// depths). Coverage 0: no sample is in front.
  Fragment FrontFragment(const ABufferTriangle& tri, int px, int py, std::uint64_t mask) const {
    const RasterTriangle& t = *tri.triangle;
    const std::size_t base = SampleBase(px, py);
    Fragment f = SurfaceOf(tri);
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
    return f;
  }

  /// A transparent fragment of `tri`, no samples yet.
  static Fragment SurfaceOf(const ABufferTriangle& tri) {
    Fragment f;
    f.mesh_id = tri.mesh_id;
    f.prim_id = tri.triangle->prim;
    f.alpha = tri.alpha;
    return f;
  }

  /// The depth kernels' view of triangle i at pixel (px, py).
  DepthPixel PixelOf(std::uint32_t i, int px, int py, std::uint64_t mask) const {
    return DepthPixel{&tris_[i].triangle->depth, c_.offsets, px, py, mask, reversed_, i};
  }

  // SampleDepth (tile.h) inline, the same operations: the sample in pixels
  // (an exact scaling by 2^-bits), the plane, the clamp, the stored value.
  float Depth(const RasterTriangle& t, const SamplePoint& p) const {
    const double d = std::clamp(
        t.depth.Evaluate(static_cast<double>(p.x) * unit_, static_cast<double>(p.y) * unit_), 0.0,
        1.0);
    return float_depth_ ? static_cast<float>(d) : StoreDepth(sc_.format, d);
  }

  // Pixel (px, py)'s index in the area, row-major: its list, and its
  // samples from SampleBase.
  std::size_t PixelIndex(int px, int py) const {
    return static_cast<std::size_t>(py - area_.y0) * area_.width() + (px - area_.x0);
  }

  PixelList& List(int px, int py) { return s_.lists[PixelIndex(px, py)]; }

  std::size_t SampleBase(int px, int py) const { return PixelIndex(px, py) * samples_; }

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
  TileRect area_;  // the pixels of the lists and samples
  int samples_;
  double unit_;       // pixels per sub-pixel unit
  bool float_depth_;  // f32 formats store the float of d, no quantization
  bool reversed_;
};

/// The three phases of `run` (an ABufferRun path) over the pixels of `area`:
/// every opaque triangle, then every transparent one, then each pixel's
/// opaque fragments; this order keeps the lists independent of submission
/// order.
template <typename Run>
void RunPhases(Run& run, const std::vector<ABufferTriangle>& triangles, const TileRect& area,
               ListCounts& counts) {
  for (std::uint32_t i = 0; i < triangles.size(); ++i) {
    if (triangles[i].alpha >= 1.0f) run.Opaque(i);
  }
  for (std::uint32_t i = 0; i < triangles.size(); ++i) {
    if (triangles[i].alpha < 1.0f) run.Transparent(i, counts);
  }
  for (int py = area.y0; py <= area.y1; ++py) {
    for (int px = area.x0; px <= area.x1; ++px) run.OpaqueFragments(px, py, counts);
  }
}

}  // namespace tessera::raster::detail
