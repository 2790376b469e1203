// The sample loop: coverage by the three fixed-point edge functions with the
// top-left bias, depth by the precision contract, and the strict depth test
// (ties keep the triangle submitted first); depth and ids are stored, no
// barycentrics (shading derives them on demand). PerspectiveBary serves the
// A-buffer's fragments.
#include <algorithm>
#include <cmath>

#include "raster/detail/tile.h"

namespace tessera::raster::detail {

float SampleDepth(const RasterTriangle& triangle, std::int64_t sx, std::int64_t sy, int bits,
                  DepthFormat format) {
  // |sx|, |sy| < 2^30, so the conversion to pixels is exact.
  const double x = FixedToPixels(sx, bits);
  const double y = FixedToPixels(sy, bits);
  const double d = std::clamp(triangle.depth.Evaluate(x, y), 0.0, 1.0);
  return StoreDepth(format, d);
}

// Perspective-correct barycentrics of the original triangle. With screen
// weights λ_k = e_k / area of the piece's vertices, clip w_k and original
// barycentrics B_k:  β = Σ λ_k B_k / w_k  /  Σ λ_k / w_k. The area cancels,
// so q_k = e_k / w_k is used directly (e_k >= 0 at a covered sample and
// Σ e_k = area > 0, so the denominator is positive).
glm::dvec3 PerspectiveBary(const RasterTriangle& t, std::int64_t e0, std::int64_t e1,
                           std::int64_t e2) {
  const double q0 = static_cast<double>(e0) * t.inv_w[0];
  const double q1 = static_cast<double>(e1) * t.inv_w[1];
  const double q2 = static_cast<double>(e2) * t.inv_w[2];
  const double den = (q0 + q1) + q2;
  return ((q0 * t.bary[0] + q1 * t.bary[1]) + q2 * t.bary[2]) / den;
}

std::int64_t RasterizeTriangle(const RasterTriangle& t, std::uint32_t mesh_id,
                               const SampleContext& context, const SampleTargets& targets) {
  return RasterizeTriangleRect(t, mesh_id, context, targets,
                               PixelRect{t.px_min, t.px_max, t.py_min, t.py_max});
}

std::int64_t RasterizeTriangleRect(const RasterTriangle& t, std::uint32_t mesh_id,
                                   const SampleContext& context, const SampleTargets& targets,
                                   const PixelRect& rect) {
  const int bits = context.subpixel_bits;
  const std::vector<std::int64_t>& ox = *context.sample_x;
  const std::vector<std::int64_t>& oy = *context.sample_y;
  const int num_samples = static_cast<int>(ox.size());
  VisibilityBuffer* vis = targets.visibility;
  std::int64_t written = 0;
  for (int py = rect.y0; py <= rect.y1; ++py) {
    for (int px = rect.x0; px <= rect.x1; ++px) {
      for (int s = 0; s < num_samples; ++s) {
        const std::int64_t sx = SampleToFixed(px, ox[s], bits);
        const std::int64_t sy = SampleToFixed(py, oy[s], bits);
        const std::int64_t e0 = EvaluateEdge(t.edges[0], sx, sy);
        if (e0 + t.edges[0].bias < 0) continue;
        const std::int64_t e1 = EvaluateEdge(t.edges[1], sx, sy);
        if (e1 + t.edges[1].bias < 0) continue;
        const std::int64_t e2 = EvaluateEdge(t.edges[2], sx, sy);
        if (e2 + t.edges[2].bias < 0) continue;

        const std::size_t index =
            (static_cast<std::size_t>(py) * context.width + px) * num_samples + s;
        if (targets.coverage != nullptr) {
          ++(t.front ? targets.coverage->front : targets.coverage->back)[index];
        }
        if (vis == nullptr) continue;
        const float depth = ContractDepth(t, sx, sy, e1, e2, context);
        if (context.depth_test && !DepthCloser(context.format, depth, vis->depth[index])) {
          continue;
        }
        vis->depth[index] = depth;
        vis->mesh_id[index] = mesh_id;
        vis->prim_id[index] = t.prim;
        ++written;
      }
    }
  }
  return written;
}

}  // namespace tessera::raster::detail
