// Diagnostics shared by the raster-against-truth tests: what the
// classification saw at unexplained samples, and how close the largest depth
// tie came to its tolerance.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "compare/compare.h"
#include "compare/detail/classify.h"

namespace tessera::test {

inline glm::dvec2 SampleAt(const VisibilityBuffer& b, std::size_t i) {
  const std::size_t per_pixel = b.pattern.offsets.size();
  const std::size_t pixel = i / per_pixel;
  return b.SamplePosition(static_cast<int>(pixel % b.width), static_cast<int>(pixel / b.width),
                          static_cast<int>(i % per_pixel));
}

/// Prints up to `limit` unexplained samples with both surfaces' exact depth,
/// distance to their clipped polygon's boundary and whether they cover it.
inline void ExplainUnexplained(const scene::Scene& scene, const RenderOptions& options,
                               const VisibilityBuffer& r, const VisibilityBuffer& t,
                               const compare::Report& report, int limit) {
  compare::detail::TriangleCache cache(scene, options.depth);
  int shown = 0;
  for (std::size_t i = 0; i < report.classes.size() && shown < limit; ++i) {
    if (report.classes[i] != compare::SampleClass::kUnexplained) continue;
    ++shown;
    const glm::dvec2 s = SampleAt(r, i);
    std::printf("unexplained at (%.4f, %.4f), %s, %d bits\n", s.x, s.y,
                std::string(ToString(options.depth)).c_str(), options.subpixel_bits);
    for (const VisibilityBuffer* b : {&r, &t}) {
      std::printf("  %s: mesh %u prim %u depth %.9g", b == &r ? "raster" : "truth", b->mesh_id[i],
                  b->prim_id[i], b->depth[i]);
      if (b->mesh_id[i] != kNoHit) {
        const auto& tri = cache.Get(b->mesh_id[i], b->prim_id[i]);
        std::printf(" exact %.9g boundary %.3g px inside %d", cache.WindowDepthAt(tri, s),
                    compare::detail::DistanceToBoundary(tri.polygon, s),
                    compare::detail::InsideConvex(tri.polygon, s));
      }
      std::printf("\n");
    }
  }
}

/// The largest |d_raster - d_truth| / DepthResolution over the samples
/// classified as depth ties between two surfaces (exact depths).
inline double LargestTie(const scene::Scene& scene, const RenderOptions& options,
                         const VisibilityBuffer& r, const VisibilityBuffer& t,
                         const compare::Report& report) {
  compare::detail::TriangleCache cache(scene, options.depth);
  double largest = 0.0;
  for (std::size_t i = 0; i < report.classes.size(); ++i) {
    if (report.classes[i] != compare::SampleClass::kDepthTie) continue;
    if (r.mesh_id[i] == kNoHit || t.mesh_id[i] == kNoHit) continue;
    const glm::dvec2 s = SampleAt(r, i);
    const double da = cache.WindowDepthAt(cache.Get(r.mesh_id[i], r.prim_id[i]), s);
    const double db = cache.WindowDepthAt(cache.Get(t.mesh_id[i], t.prim_id[i]), s);
    largest =
        std::fmax(largest, std::fabs(da - db) / DepthResolution(options.depth, std::fmax(da, db)));
  }
  return largest;
}

}  // namespace tessera::test
