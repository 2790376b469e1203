// The mismatch classes as functions of the exact geometry: the edge band
// (vertex snapping), the depth-tie tolerance (storage resolution) and the
// classification of one mismatching sample. See docs/verification.md.
#pragma once

#include <cstdint>
#include <glm/glm.hpp>

#include "compare/compare.h"
#include "compare/detail/screen_triangle.h"

namespace tessera::compare::detail {

/// Float formats: surfaces whose exact window depths differ by at most this
/// many float spacings at that depth may be ordered either way by Embree's
/// single-precision t and the rasterizer's float depth (derivation in
/// docs/verification.md).
inline constexpr double kFloatTieSpacings = 8.0;

/// Snapping rounds each vertex coordinate to the nearest multiple of
/// 2h = 2^-subpixel_bits px, i.e. by at most h = 2^-(subpixel_bits+1) px per
/// axis and h·√2 in distance; every point of an edge (a convex combination
/// of its ends) then moves by at most h·√2, so a sample farther than that
/// from every edge cannot change side.
double EdgeBand(int subpixel_bits);

/// Largest |d_a - d_b| (window depth, near d) at which two surfaces are tied
/// in `format`: one quantum for integer formats, kFloatTieSpacings float
/// spacings for float formats.
double DepthTieTolerance(DepthFormat format, double d);

/// The fast contract's depth error bound (docs/verification.md) for a
/// triangle seen at exact window depth d, from the exact geometry alone:
/// its snapped vertices lie within h·√2 of its clipped polygon (h the half
/// grid step), so the plane there is within |∇d|·(D + h√2) of d and two of
/// them within |∇d|·(D + 2h√2) of each other, D the polygon's diameter.
/// Infinite for a triangle seen edge-on.
double FastDepthBound(const ScreenTriangle& triangle, double d, int subpixel_bits);

/// One hit of either buffer at the sample being classified.
struct Hit {
  std::uint32_t mesh = kNoHit;
  std::uint32_t prim = kNoHit;
  bool valid() const { return mesh != kNoHit; }
  friend bool operator==(const Hit&, const Hit&) = default;
};

/// Classifies a mismatching sample at screen position `s`: edge before
/// depth tie before unexplained (never agree).
SampleClass ClassifyMismatch(TriangleCache& cache, const RenderOptions& options, glm::dvec2 s,
                             Hit raster, Hit truth);

/// Adds one sample of class `c` to the report's count of that class.
inline void CountClass(SampleClass c, Report& report) {
  switch (c) {
    case SampleClass::kAgree: ++report.agree; break;
    case SampleClass::kEdge: ++report.edge; break;
    case SampleClass::kDepthTie: ++report.depth_tie; break;
    case SampleClass::kPixelOrder:
      ++report.pixel_order;
      break;
    case SampleClass::kUnexplained: ++report.unexplained; break;
  }
}

}  // namespace tessera::compare::detail
