// raster: the image-space z-buffer. This header exposes the scalar reference
// rasterizer, the oracle every faster engine must match bit for bit:
// vertex transform → frustum cull by outcodes → homogeneous clip (near/far,
// guard band only when snapping would overflow) → snap to the sub-pixel grid
// → backface / zero-area cull → edge functions in 64-bit integers with the
// top-left rule → depth test (ties keep the earlier triangle).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/core.h"
#include "scene/scene.h"

namespace tessera::raster {

/// Renders every instance of `scene` into `out` (reset to the scene's size,
/// `pattern` and options.depth first), in submission order: instances in
/// order, triangles in index order. Counts every triangle by fate in
/// `stats.counts`:
///   triangles.input, triangles.culled.frustum, triangles.culled.backface,
///   triangles.culled.zero_area, triangles.culled.small, triangles.clipped,
///   triangles.rasterized, samples.written (depth test passed)
/// and times `stats.timings_ms` raster.vertex (the vertex stage, inside
/// setup), raster.frontend (the rest of setup), raster.backend (the sample
/// loop).
/// Each input triangle has exactly one fate (input = cluster_frustum +
/// cluster_cone + frustum + backface + zero_area + small + rasterized, the
/// cluster counts being triangles.culled.cluster_* of whole clusters dropped
/// before the vertex stage, detail/clusters.h; a triangle that clipping leaves empty
/// counts as frustum); clipped counts triangles cut by the near, far or
/// guard-band planes, in addition. Sets stats.info engine=reference and
/// isa=scalar. Throws Error for subpixel_bits other than 4, 8, 12, 16, an
/// image too large for the fixed-point range (width or height above
/// 2^(30 - subpixel_bits) - 1), a bad sample pattern, an invalid camera,
/// out-of-range indices or non-finite transformed vertices.
void RasterizeReference(const scene::Scene& scene, const RenderOptions& options,
                        const SamplePattern& pattern, VisibilityBuffer& out, Stats& stats);

/// The parallel tiled engine: the same contract, counters and output as
/// RasterizeReference, bit for bit, for any options.threads and tile_px
/// (a multiple of 8 from 8 to 1024, else Error). Additionally counts the
/// coverage descent's 8x8 blocks (blocks.rejected: outside an edge,
/// blocks.full, blocks.partial, blocks.rejected_hiz: behind the block's
/// hierarchical depth, with the depth test and options.hierarchical_depth) and
/// blocks.direct, the triangle-tile pairs small enough to skip the descent
/// (these depend on tile_px), bins.refs (per-tile bin references written:
/// one per tile a small triangle's box touches) and bins.large (triangles
/// whose box spans more than 16 tiles and a quarter of a tile row, binned
/// once per tile row instead;
/// both depend on tile_px), times raster.vertex, raster.frontend and
/// raster.bin (shares of the per-chunk setup-and-bin loop, by CPU time over
/// the workers), raster.backend (the tile stage) and raster.other (the rest
/// of the frame: cluster culling, planning, clearing untouched tiles),
/// blocks.narrow_rejected_hiz and blocks.rows32_behind (narrow boxes, and
/// vectors of the int32 rows, behind the triangle's nearest depth),
/// records.small, records.wide and records.full under the fast contract
/// (32-byte, 64-byte and full records), vertices.pass (vertices the
/// frame's vertex pass transformed: meshes whose vertex order does not
/// follow their triangles, under the fast contract), sets counts.threads and
/// stats.info engine=tiled, isa=<ToString of the Isa that ran>. The hierarchical
/// depth and kCullOcclusion are conservative: the output is the same with
/// or without them.
/// options.threads workers (0: all hardware threads) run in a task arena of
/// this frame.
void RasterizeTiled(const scene::Scene& scene, const RenderOptions& options,
                    const SamplePattern& pattern, VisibilityBuffer& out, Stats& stats);

/// The tiled engine's frame memory (set-up records, bins, per-tile counters,
/// hierarchical depth, lane tables), kept between frames so that a renderer
/// drawing frame after frame allocates and faults in none of it again. Holds
/// no result: any scene, size, pattern or option may follow any other, and a
/// frame that failed leaves it as usable as a fresh one. Not thread-safe: one
/// frame at a time per workspace.
class TiledWorkspace {
 public:
  TiledWorkspace();
  ~TiledWorkspace();
  TiledWorkspace(TiledWorkspace&&) noexcept;
  TiledWorkspace& operator=(TiledWorkspace&&) noexcept;
  /// Bytes the workspace holds (capacity, not use).
  std::size_t bytes() const;

  struct State;  ///< defined by the engine (tiled.cpp)

 private:
  friend void RasterizeTiled(const scene::Scene&, const RenderOptions&, const SamplePattern&,
                             VisibilityBuffer&, Stats&, TiledWorkspace&);
  std::unique_ptr<State> state_;
};

/// RasterizeTiled with its frame memory taken from (and left in) `workspace`.
/// `out` keeps its storage when it is large enough; the engine clears each
/// tile itself while the tile is in cache (VisibilityBuffer::Resize), so
/// rendering into the previous frame's buffer writes every sample once.
void RasterizeTiled(const scene::Scene& scene, const RenderOptions& options,
                    const SamplePattern& pattern, VisibilityBuffer& out, Stats& stats,
                    TiledWorkspace& workspace);

/// Where RasterizeABuffer writes: the fragment lists (required) and,
/// optionally, the per-sample visibility of the opaque surfaces alone (the
/// A-buffer's z-buffer pass, on the same pattern).
struct ABufferTargets {
  FragmentBuffer* fragments = nullptr;
  VisibilityBuffer* opaque = nullptr;
};

/// The A-buffer (Carpenter 1984; docs/abuffer.md): per pixel a front-to-back
/// list of fragments with a coverage mask over `pattern` (1..64 samples).
/// Same setup, culling, fill rule and validation as RasterizeReference; an
/// instance is transparent when its material opacity is below 1. Per tile
/// (parallel, options.threads), opaque triangles are depth-tested per sample
/// (ties keep the lower mesh id, then primitive id, which is the z-buffer's
/// submission order); each pixel's opaque samples become one fragment per
/// primitive; transparent triangles contribute a fragment per pixel with the
/// samples where they cover and lie in front of the opaque surface, merged
/// with fragments of the same primitive. At most options.abuffer_budget
/// fragments per pixel are kept: an overflow merges the two deepest
/// (counted). Without overflow the buffer does not depend on submission
/// order; it never depends on threads or tile_px. Counts (besides the
/// triangle counters) abuffer.fragments, abuffer.insertions,
/// abuffer.overflow_pixels, abuffer.merged, abuffer.culled (behind a full
/// opaque fragment), abuffer.memory.bytes (the frame's fragment lists),
/// abuffer.memory.worst_pixel_bytes, abuffer.memory.tile_pool_bytes (one
/// tile's working set); info abuffer.memory.avg_pixel_bytes, engine=abuffer,
/// isa; timings raster.vertex (0: setup transforms each chunk's vertices, its
/// time is in raster.setup), raster.setup, raster.bin, raster.tiles (the
/// bands of tiles, with the gather of each band's lists beside the next
/// band's tiles), raster.tiles_cpu (the tile stage's CPU time summed over
/// its threads), raster.gather (the gather's own time, most of it within
/// raster.tiles). Throws Error for more than 64 samples, a budget outside
/// 1..1024, a material opacity outside [0, 1] or depth_test off.
void RasterizeABuffer(const scene::Scene& scene, const RenderOptions& options,
                      const SamplePattern& pattern, const ABufferTargets& targets, Stats& stats);

/// The A-buffer's frame memory (every chunk's set-up records, bins and
/// vertex window, the per-thread tile pools, sample buffers and arenas, the
/// tiles' results), kept between frames as TiledWorkspace keeps the tiled
/// engine's. A class of its own: the A-buffer keeps a whole frame's chunks
/// where the tiled engine keeps one pass's, and a renderer only ever needs
/// one of the two. Holds no result: any scene, size, pattern, budget or
/// option may follow any other, and a frame that failed leaves it as usable
/// as a fresh one. Not thread-safe: one frame at a time per workspace.
class ABufferWorkspace {
 public:
  ABufferWorkspace();
  ~ABufferWorkspace();
  ABufferWorkspace(ABufferWorkspace&&) noexcept;
  ABufferWorkspace& operator=(ABufferWorkspace&&) noexcept;
  /// Bytes the workspace holds (capacity, not use).
  std::size_t bytes() const;

  struct State;  ///< defined by the engine (abuffer.cpp)
  State& state() { return *state_; }

 private:
  std::unique_ptr<State> state_;
};

/// RasterizeABuffer with its frame memory taken from (and left in)
/// `workspace`. The fragment buffer's arrays are cleared, not freed, so a
/// buffer reused from the previous frame is filled without fresh memory.
void RasterizeABuffer(const scene::Scene& scene, const RenderOptions& options,
                      const SamplePattern& pattern, const ABufferTargets& targets, Stats& stats,
                      ABufferWorkspace& workspace);

/// Debug output: how many rasterized triangles cover each sample, separately
/// for front- and back-facing ones, with no depth test. Indexed like
/// VisibilityBuffer::Index. For a closed mesh seen from outside, front and
/// back counts are equal at every sample ("a projector crossing a solid meets
/// as many visible as hidden faces").
struct CoverageCounts {
  int width = 0;
  int height = 0;
  int samples_per_pixel = 0;
  std::vector<std::uint32_t> front;
  std::vector<std::uint32_t> back;

  std::size_t Index(int x, int y, int s) const {
    return (static_cast<std::size_t>(y) * width + x) * samples_per_pixel + s;
  }
};

/// Runs the reference pipeline of RasterizeReference up to coverage (same
/// culling, clipping, snapping and fill rule, same counters except
/// samples.written) and counts coverage per sample into `counts` (reset).
void CountCoverage(const scene::Scene& scene, const RenderOptions& options,
                   const SamplePattern& pattern, CoverageCounts& counts, Stats& stats);

}  // namespace tessera::raster
