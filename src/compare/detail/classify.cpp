// Classification of one mismatching sample (see classify.h).
#include "compare/detail/classify.h"

#include <cmath>

namespace tessera::compare::detail {

double EdgeBand(int subpixel_bits) {
  return std::ldexp(1.0, -(subpixel_bits + 1)) * std::sqrt(2.0);
}

double DepthTieTolerance(DepthFormat format, double d) {
  if (format == DepthFormat::kU16 || format == DepthFormat::kU24) {
    // Two surfaces less than one level apart may round to the same level,
    // and then submission order, not depth, picks the winner.
    return DepthResolution(format, d);
  }
  return kFloatTieSpacings * DepthResolution(format, d);
}

double FastDepthBound(const ScreenTriangle& triangle, double d, int subpixel_bits) {
  const double diameter = triangle.diameter;
  const double snap = std::ldexp(1.0, -(subpixel_bits + 1)) * std::sqrt(2.0);
  const double largest = std::fabs(d) + triangle.depth_gradient * (diameter + snap);
  const double spread = triangle.depth_gradient * (diameter + 2.0 * snap);
  // Setup's u (2M + 7Δ)(1 + 2^-10) + 2^-48 · scale, u = 2^-24, with M and Δ
  // bounded as above; 2^-6 of slack holds this function's own rounding and
  // the double evaluations' 2^-48 · scale (scale <= M + Δ).
  return std::ldexp((2.0 * largest + 7.0 * spread) * (1.0 + std::ldexp(1.0, -6)), -24);
}

SampleClass ClassifyMismatch(TriangleCache& cache, const RenderOptions& options, glm::dvec2 s,
                             Hit raster, Hit truth) {
  const double band = EdgeBand(options.subpixel_bits);
  // The fast contract moves each depth a frame stores by up to its bound:
  // a tie is within the format's tolerance plus both bounds.
  const bool fast = ContractOf(options) == Precision::kFast;
  const auto fast_bound = [&](const ScreenTriangle* t, double d) {
    return fast && t != nullptr ? FastDepthBound(*t, d, options.subpixel_bits) : 0.0;
  };
  const ScreenTriangle* a = raster.valid() ? &cache.Get(raster.mesh, raster.prim) : nullptr;
  const ScreenTriangle* b = truth.valid() ? &cache.Get(truth.mesh, truth.prim) : nullptr;
  // Edge: within snapping reach of an edge of either triangle (this also
  // covers a whole sliver whose polygon lies inside the band).
  if (a != nullptr && DistanceToBoundary(a->polygon, s) <= band) return SampleClass::kEdge;
  if (b != nullptr && DistanceToBoundary(b->polygon, s) <= band) return SampleClass::kEdge;
  if (a == nullptr || b == nullptr) {
    // One side sees nothing: the clear value is the far plane, so a surface
    // whose depth the format cannot tell from the far plane stores the clear
    // value and fails the strict depth test (u16 at d > 1 - q/2, say), while
    // the truth's rays reach exactly to far: a tie with the far plane.
    const ScreenTriangle* seen = a != nullptr ? a : b;
    if (seen == nullptr || !InsideConvex(seen->polygon, s)) return SampleClass::kUnexplained;
    const double d = cache.WindowDepthAt(*seen, s);
    const double d_far = ClearDepth(options.depth);
    if (!std::isfinite(d)) return SampleClass::kUnexplained;
    return std::fabs(d - d_far) <=
                   DepthTieTolerance(options.depth, std::fmax(d, d_far)) + fast_bound(seen, d)
               ? SampleClass::kDepthTie
               : SampleClass::kUnexplained;
  }
  // Depth tie: both cover the sample (no edge is within the band, so
  // "inside or within the band" is plain inside here) and their exact
  // depths are closer than the format can tell apart.
  if (!InsideConvex(a->polygon, s) || !InsideConvex(b->polygon, s)) {
    return SampleClass::kUnexplained;
  }
  const double da = cache.WindowDepthAt(*a, s);
  const double db = cache.WindowDepthAt(*b, s);
  if (!std::isfinite(da) || !std::isfinite(db)) return SampleClass::kUnexplained;
  const double tolerance = DepthTieTolerance(options.depth, std::fmax(da, db)) +
                           fast_bound(a, da) + fast_bound(b, db);
  return std::fabs(da - db) <= tolerance ? SampleClass::kDepthTie : SampleClass::kUnexplained;
}

}  // namespace tessera::compare::detail
