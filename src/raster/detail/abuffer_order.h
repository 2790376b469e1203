// The A-buffer's exact per-sample order (docs/abuffer.md "Where the order is
// not exact: crossing fragments"): a tile flags the pixels whose fragments
// overlap in depth at a common sample while their lists are in cache, the
// gather lists them, and then those pixels get every crossing fragment's
// depth at every sample, so that each sample composites its surfaces in its
// own depth order (FragmentBuffer::SampleOrder).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/core.h"
#include "raster/detail/setup.h"
#include "raster/detail/tile.h"

namespace tessera::raster::detail {

/// A chunk's set-up triangles, for looking a fragment's surface up: the
/// records of triangles [begin, ...) of `instance`, in submission order (so
/// by primitive id, the fan pieces of a clipped triangle one after another).
struct TriangleRun {
  std::uint32_t instance = 0;
  std::size_t begin = 0;
  const RasterTriangle* triangles = nullptr;
  std::size_t count = 0;
};

/// Whether a pixel's finished list (n fragments in FragmentBefore's order)
/// makes it a crossing pixel: two fragments covering a common sample whose
/// depth intervals [depth_far, depth] overlap or touch, so that some
/// sample's own order may differ from the list's. A list with a NaN depth
/// never does (its order is the list's). The scalar reference of the tile
/// stage's kernel (CrossingRow), which also asks it of the few lists that
/// kernel names.
///
/// Whether fragments a and b (a before b in a list) share a sample and have
/// overlapping or touching depth intervals: b begins no farther than a's
/// depth_far.
template <bool kReversed>
bool TouchingPair(const Fragment& a, const Fragment& b) {
  const bool a_ends_nearer = kReversed ? a.depth_far > b.depth : a.depth_far < b.depth;
  return (a.coverage & b.coverage) != 0 && !a_ends_nearer;
}
inline bool TouchingPair(DepthFormat format, const Fragment& a, const Fragment& b) {
  return format == DepthFormat::kF32Reversed ? TouchingPair<true>(a, b) : TouchingPair<false>(a, b);
}

/// A sweep in list order (nearest depth first): fragment i can overlap a
/// later j only while j begins no farther than i's depth_far, and once a
/// fragment begins farther every later one does too, so the earlier
/// fragments still in reach (`active`, a few on a surface's edge pixels)
/// are pruned as the sweep goes, and j crosses one of them exactly when it
/// shares a sample with one still active.
template <bool kReversed>
bool IsCrossingList(const Fragment* f, std::size_t n) {
  const auto closer = [](float a, float b) { return kReversed ? a > b : a < b; };
  // First, without branches: whether any fragment begins no farther than
  // the farthest depth of those before it, which a crossing needs; the
  // interiors of nested surfaces never do, and skip the sweep.
  float farthest = f[0].depth_far;
  bool touch = false;
  for (std::size_t j = 1; j < n; ++j) {
    touch |= !closer(farthest, f[j].depth);
    farthest = closer(farthest, f[j].depth_far) ? f[j].depth_far : farthest;
  }
  if (!touch) return false;
  constexpr int kMaxActive = 16;
  std::uint32_t active[kMaxActive];
  int count = 0;
  bool crossing = false;
  for (std::size_t j = 0; j < n && !crossing; ++j) {
    std::uint64_t reach = 0;  // the samples of the fragments still active
    int kept = 0;
    for (int a = 0; a < count; ++a) {  // without branches: the outcome is data
      const Fragment& e = f[active[a]];
      const bool keep = !closer(e.depth_far, f[j].depth);
      active[kept] = active[a];
      kept += keep ? 1 : 0;
      reach |= keep ? e.coverage : 0;
    }
    count = kept;
    crossing = (reach & f[j].coverage) != 0;
    if (count == kMaxActive) {
      // Too many at once (a deep stack of touching fragments): whatever
      // remains is decided pairwise.
      for (std::size_t k = j; k < n && !crossing; ++k) {
        for (std::size_t i = 0; i < k && !crossing; ++i) {
          crossing = TouchingPair<kReversed>(f[i], f[k]);
        }
      }
      break;
    }
    active[count++] = static_cast<std::uint32_t>(j);
  }
  if (!crossing) return false;
  for (std::size_t j = 0; j < n; ++j) {
    if (f[j].depth != f[j].depth || f[j].depth_far != f[j].depth_far) return false;  // NaN
  }
  return true;
}
inline bool IsCrossingList(DepthFormat format, const Fragment* f, std::size_t n) {
  return n >= 2 && (format == DepthFormat::kF32Reversed ? IsCrossingList<true>(f, n)
                                                        : IsCrossingList<false>(f, n));
}

/// The tile results' per-pixel flag byte: bit 0 the list was approximated
/// (FragmentBuffer::approximated), bit 1 it is a crossing pixel.
inline constexpr std::uint8_t kListApproximated = 1;
inline constexpr std::uint8_t kListCrossing = 2;

/// What OrderCrossingPixels found, for stats.
struct CrossingCounts {
  std::int64_t pixels = 0;
  std::int64_t samples = 0;  ///< samples of crossing pixels covered by two fragments or more
  std::size_t bytes = 0;     ///< the per-sample depths kept
};

/// Fills the per-sample depths of a gathered frame's crossing pixels (whose
/// indices, ascending, the gather put in out.crossing_pixels): for a
/// fragment that crosses another, SampleDepth of its triangle (the piece of
/// it that covers the sample), the bits the tile stage compared; for one
/// apart from the others, or merged, its nearest depth at each covered
/// sample. `runs` are the frame's chunks in submission order. Runs in the caller's task arena; the
/// result does not depend on its thread count.
CrossingCounts OrderCrossingPixels(const SampleContext& context,
                                   const std::vector<TriangleRun>& runs, FragmentBuffer& out);

}  // namespace tessera::raster::detail
