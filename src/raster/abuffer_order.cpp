// The A-buffer's exact per-sample order (detail/abuffer_order.h): crossing
// pixels found from the fragments' depth intervals, then, for those only,
// every fragment's depth at every covered sample recomputed from its
// triangle, in parallel over pixels and independent of the thread count.
#include "raster/detail/abuffer_order.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <utility>

#include "raster/detail/fixed.h"

namespace tessera::raster::detail {

namespace {

// The records of the fragment's surface: one triangle, or its fan pieces
// one after another; empty if the frame set up no such triangle.
struct Records {
  const RasterTriangle* begin = nullptr;
  const RasterTriangle* end = nullptr;
};
Records SurfaceRecords(const std::vector<TriangleRun>& runs, const Fragment& f) {
  // The last run of f's instance that begins at or before its primitive.
  const auto key = std::make_pair(f.mesh_id, std::size_t{f.prim_id});
  const auto run = std::upper_bound(
      runs.begin(), runs.end(), key,
      [](const auto& k, const TriangleRun& r) { return k < std::make_pair(r.instance, r.begin); });
  if (run == runs.begin() || (run - 1)->instance != f.mesh_id) return {};
  const TriangleRun& r = *(run - 1);
  const auto by_prim = [](const RasterTriangle& t, std::uint32_t p) { return t.prim < p; };
  const RasterTriangle* first =
      std::lower_bound(r.triangles, r.triangles + r.count, f.prim_id, by_prim);
  const RasterTriangle* last = first;
  while (last != r.triangles + r.count && last->prim == f.prim_id) ++last;
  return {first, last};
}

// Of a surface's records, the one covering fixed-point sample (sx, sy): a
// fan piece of a clipped triangle covers its own samples (the fill rule
// gives each sample to one piece).
const RasterTriangle* CoveringRecord(const Records& r, std::int64_t sx, std::int64_t sy) {
  if (r.end - r.begin == 1) return r.begin;
  for (const RasterTriangle* t = r.begin; t != r.end; ++t) {
    if (TriangleCovers(t->edges, sx, sy)) return t;
  }
  return r.begin;
}

// Whether fragment j of a pixel's list (n fragments) shares a sample with
// another whose depth interval overlaps or touches its own.
bool Crosses(DepthFormat format, const Fragment* list, std::size_t n, std::size_t j) {
  for (std::size_t i = 0; i < n; ++i) {
    if (i != j && TouchingPair(format, list[std::min(i, j)], list[std::max(i, j)])) return true;
  }
  return false;
}

}  // namespace

CrossingCounts OrderCrossingPixels(const SampleContext& context,
                                   const std::vector<TriangleRun>& runs, FragmentBuffer& out) {
  const std::size_t samples = out.pattern.offsets.size();
  out.crossing_first.assign(1, 0);
  for (const std::uint32_t p : out.crossing_pixels) {
    out.crossing_first.push_back(
        out.crossing_first.back() +
        static_cast<std::uint32_t>((out.first[p + 1] - out.first[p]) * samples));
  }
  out.crossing_depth.assign(out.crossing_first.back(), 0.0f);
  const int bits = context.subpixel_bits;
  const std::size_t width = static_cast<std::size_t>(out.width);
  std::vector<std::int64_t> twice_covered(out.crossing_pixels.size(), 0);
  tbb::parallel_for(std::size_t{0}, out.crossing_pixels.size(), [&](std::size_t k) {
    const std::size_t p = out.crossing_pixels[k];
    const int px = static_cast<int>(p % width), py = static_cast<int>(p / width);
    float* depth = out.crossing_depth.data() + out.crossing_first[k];
    const Fragment* list = out.fragments.data() + out.first[p];
    const std::size_t n = out.first[p + 1] - out.first[p];
    std::uint64_t seen = 0, twice = 0;
    for (std::size_t j = 0; j < n; ++j, depth += samples) {
      const Fragment& f = list[j];
      twice |= seen & f.coverage;
      seen |= f.coverage;
      if (f.merged || !Crosses(out.depth_format, list, n, j)) {
        // Apart in depth from every fragment it shares a sample with, any
        // key inside its interval orders it right at each of its samples.
        // A merged fragment (an overflowing list) stands for several
        // surfaces at or behind its nearest depth: that depth keys it, so
        // that it sorts no later than any of them (compare checks such a
        // pixel in front of its first merged fragment only).
        for (std::uint64_t m = f.coverage; m != 0; m &= m - 1) depth[std::countr_zero(m)] = f.depth;
        continue;
      }
      const Records records = SurfaceRecords(runs, f);
      for (std::uint64_t m = f.coverage; m != 0; m &= m - 1) {
        const int s = std::countr_zero(m);
        const std::int64_t sx = SampleToFixed(px, (*context.sample_x)[s], bits);
        const std::int64_t sy = SampleToFixed(py, (*context.sample_y)[s], bits);
        // A fragment names a triangle the frame set up; were one missing
        // (a bug in the lists), its sample would keep the fragment's depth.
        depth[s] = records.begin == records.end ? f.depth
                                                : SampleDepth(*CoveringRecord(records, sx, sy), sx,
                                                              sy, bits, context.format);
      }
    }
    twice_covered[k] = std::popcount(twice);
  });
  CrossingCounts counts;
  counts.pixels = static_cast<std::int64_t>(out.crossing_pixels.size());
  for (const std::int64_t n : twice_covered) counts.samples += n;
  counts.bytes = out.crossing_depth.size() * sizeof(float) +
                 (out.crossing_pixels.size() + out.crossing_first.size()) * sizeof(std::uint32_t);
  return counts;
}

}  // namespace tessera::raster::detail
