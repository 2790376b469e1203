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

SampleClass ClassifyMismatch(TriangleCache& cache, const RenderOptions& options, glm::dvec2 s,
                             Hit raster, Hit truth) {
  const double band = EdgeBand(options.subpixel_bits);
  const ScreenTriangle* a = raster.valid() ? &cache.Get(raster.mesh, raster.prim) : nullptr;
  const ScreenTriangle* b = truth.valid() ? &cache.Get(truth.mesh, truth.prim) : nullptr;
  // Edge: within snapping reach of an edge of either triangle (this also
  // covers a whole sliver whose polygon lies inside the band).
  if (a != nullptr && DistanceToBoundary(a->polygon, s) <= band) return SampleClass::kEdge;
  if (b != nullptr && DistanceToBoundary(b->polygon, s) <= band) return SampleClass::kEdge;
  if (a == nullptr || b == nullptr) return SampleClass::kUnexplained;
  // Depth tie: both cover the sample (no edge is within the band, so
  // "inside or within the band" is plain inside here) and their exact
  // depths are closer than the format can tell apart.
  if (!InsideConvex(a->polygon, s) || !InsideConvex(b->polygon, s)) {
    return SampleClass::kUnexplained;
  }
  const double da = cache.WindowDepthAt(*a, s);
  const double db = cache.WindowDepthAt(*b, s);
  if (!std::isfinite(da) || !std::isfinite(db)) return SampleClass::kUnexplained;
  const double tolerance = DepthTieTolerance(options.depth, std::fmax(da, db));
  return std::fabs(da - db) <= tolerance ? SampleClass::kDepthTie : SampleClass::kUnexplained;
}

}  // namespace tessera::compare::detail
