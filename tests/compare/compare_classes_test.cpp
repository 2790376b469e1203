// The mismatch classes on hand-built scenes and synthetic buffers: every
// class is reached, the edge band is exactly h·√2 (not a hair wider), ties
// follow the format's resolution, and the near-plane clip edge is an edge.
#include <gtest/gtest.h>

#include <cmath>

#include "compare/compare.h"
#include "compare/fixtures.h"

namespace tessera {
namespace {

using compare::SampleClass;
using test::AddExactTriangle;
using test::AddScreenQuad;
using test::AddScreenTriangle;
using test::CompareScene;
using test::EmptyBuffer;
using test::SetHit;

constexpr DepthFormat kFormats[] = {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU24,
                                    DepthFormat::kU16};

struct Ids {
  std::uint32_t mesh = kNoHit;
  std::uint32_t prim = 0;
};
constexpr Ids kMiss{};

// The class of pixel (x, y)'s centre sample when raster and truth name these
// surfaces there and agree everywhere else.
SampleClass ClassOf(const scene::Scene& scene, const RenderOptions& options, glm::ivec2 pixel,
                    Ids raster_ids, Ids truth_ids) {
  VisibilityBuffer raster = EmptyBuffer(scene, options.depth);
  VisibilityBuffer truth = EmptyBuffer(scene, options.depth);
  const std::size_t i = raster.Index(pixel.x, pixel.y, 0);
  if (raster_ids.mesh != kNoHit) SetHit(raster, i, raster_ids.mesh, raster_ids.prim);
  if (truth_ids.mesh != kNoHit) SetHit(truth, i, truth_ids.mesh, truth_ids.prim);
  const compare::Report report = compare::CompareBuffers(raster, truth, scene, options);
  EXPECT_EQ(report.agree, report.samples - 1);
  EXPECT_EQ(report.edge + report.depth_tie + report.unexplained, 1);
  return report.classes[i];
}

double Band(int bits) { return std::ldexp(1.0, -(bits + 1)) * std::sqrt(2.0); }

TEST(Compare, SwappedPrimitiveFarFromEdgesIsUnexplained) {
  scene::Scene scene = CompareScene();
  // Quad [8,56]×[4,32]; the sample (40.5, 28.5) is in prim 0, 3.5 px or
  // more from every edge.
  const std::uint32_t quad = AddScreenQuad(scene, {8, 32}, {56, 32}, {8, 4}, 2.0);
  const RenderOptions options;
  EXPECT_EQ(ClassOf(scene, options, {40, 28}, {quad, 1}, {quad, 0}), SampleClass::kUnexplained);
  EXPECT_EQ(ClassOf(scene, options, {40, 28}, {quad, 0}, {quad, 1}), SampleClass::kUnexplained);
  EXPECT_EQ(ClassOf(scene, options, {40, 28}, kMiss, {quad, 0}), SampleClass::kUnexplained);
  EXPECT_EQ(ClassOf(scene, options, {40, 28}, {quad, 0}, kMiss), SampleClass::kUnexplained);
}

TEST(Compare, SampleOnASharedEdgeIsEdge) {
  scene::Scene scene = CompareScene();
  // The diagonal from (12.5, 28.5) to (52.5, 8.5) passes through (32.5, 18.5).
  const std::uint32_t quad = AddScreenQuad(scene, {12.5, 28.5}, {52.5, 28.5}, {12.5, 8.5}, 3.0);
  const RenderOptions options;
  EXPECT_EQ(ClassOf(scene, options, {32, 18}, {quad, 1}, {quad, 0}), SampleClass::kEdge);
  EXPECT_EQ(ClassOf(scene, options, {32, 18}, {quad, 0}, {quad, 1}), SampleClass::kEdge);
  // Its neighbour one pixel up is ~0.9 px from the diagonal: not an edge.
  EXPECT_EQ(ClassOf(scene, options, {32, 17}, {quad, 0}, {quad, 1}), SampleClass::kUnexplained);
}

TEST(Compare, EdgeBandIsExactlyHTimesRootTwo) {
  for (int bits : {4, 8}) {
    RenderOptions options;
    options.subpixel_bits = bits;
    for (double side : {-1.0, 1.0}) {
      for (double f : {0.9, 1.1}) {
        // A vertical edge at x = 32.5 + side·f·band; the triangle lies to its
        // right, so side -1 puts the sample inside, +1 outside.
        scene::Scene scene = CompareScene();
        const double x = 32.5 + side * f * Band(bits);
        const std::uint32_t t = AddScreenTriangle(scene, {x, 34.0}, {62.0, 18.0}, {x, 2.0}, 2.0);
        const SampleClass expected = f < 1.0 ? SampleClass::kEdge : SampleClass::kUnexplained;
        const Ids tri{t, 0};
        EXPECT_EQ(ClassOf(scene, options, {32, 18}, tri, kMiss), expected)
            << bits << " bits, side " << side << ", " << f << " band";
        EXPECT_EQ(ClassOf(scene, options, {32, 18}, kMiss, tri), expected)
            << bits << " bits, side " << side << ", " << f << " band";
      }
    }
  }
}

TEST(Compare, SliverWithinTheBandIsEdge) {
  // A triangle 0.4·band wide around the sample, the kind that snaps to zero
  // area: the rasterizer may drop it where the truth sees it.
  scene::Scene scene = CompareScene();
  RenderOptions options;
  const double half = 0.2 * Band(options.subpixel_bits);
  const std::uint32_t t =
      AddScreenTriangle(scene, {32.5 - half, 30.0}, {32.5 + half, 30.0}, {32.5, 5.0}, 2.0);
  EXPECT_EQ(ClassOf(scene, options, {32, 18}, kMiss, {t, 0}), SampleClass::kEdge);
}

TEST(Compare, CoplanarOverlapIsDepthTie) {
  for (DepthFormat format : kFormats) {
    RenderOptions options;
    options.depth = format;
    scene::Scene scene = CompareScene();
    // Two different triangles of one tilted plane, both covering (32.5, 18.5).
    const glm::dvec3 o(0.1, -0.2, -6.0);
    const glm::dvec3 u(1.0, 0.2, -0.7);
    const glm::dvec3 v(-0.3, 1.0, -0.9);
    const auto p = [&](double s, double t) { return o + s * u + t * v; };
    const std::uint32_t a = AddExactTriangle(scene, p(-2, -2), p(2, -1.5), p(-1, 2));
    const std::uint32_t b = AddExactTriangle(scene, p(-1.5, -1.8), p(1.7, -1.1), p(-0.7, 1.6));
    EXPECT_EQ(ClassOf(scene, options, {32, 18}, {a, 0}, {b, 0}), SampleClass::kDepthTie)
        << ToString(format);
    EXPECT_EQ(ClassOf(scene, options, {32, 18}, {b, 0}, {a, 0}), SampleClass::kDepthTie)
        << ToString(format);
  }
}

TEST(Compare, SurfacesApartInDepthAreUnexplained) {
  for (DepthFormat format : kFormats) {
    RenderOptions options;
    options.depth = format;
    scene::Scene scene = CompareScene();
    const std::uint32_t near = AddScreenTriangle(scene, {2, 34}, {62, 34}, {32, 2}, 5.0);
    const std::uint32_t far = AddScreenTriangle(scene, {2, 34}, {62, 34}, {32, 2}, 5.01);
    EXPECT_EQ(ClassOf(scene, options, {32, 20}, {far, 0}, {near, 0}), SampleClass::kUnexplained)
        << ToString(format);
    EXPECT_EQ(ClassOf(scene, options, {32, 20}, {near, 0}, {far, 0}), SampleClass::kUnexplained)
        << ToString(format);
  }
  // Same depth, but the truth's triangle does not cover the sample at all.
  scene::Scene scene = CompareScene();
  const std::uint32_t covering = AddScreenTriangle(scene, {2, 34}, {62, 34}, {32, 2}, 5.0);
  const std::uint32_t elsewhere = AddScreenTriangle(scene, {2, 10}, {10, 10}, {6, 2}, 5.0);
  EXPECT_EQ(ClassOf(scene, RenderOptions{}, {32, 20}, {covering, 0}, {elsewhere, 0}),
            SampleClass::kUnexplained);
}

// Two camera-facing triangles whose exact window depths at every sample are
// d and d + delta, classified for a z-buffer of the given contract.
SampleClass TieClass(DepthFormat format, double d, double delta,
                     Precision precision = Precision::kExact) {
  RenderOptions options;
  options.depth = format;
  options.precision = precision;
  scene::Scene scene = CompareScene();
  const double wa = test::ViewDepthOf(format, scene.camera, d);
  const double wb = test::ViewDepthOf(format, scene.camera, d + delta);
  const std::uint32_t a = AddScreenTriangle(scene, {2, 34}, {62, 34}, {32, 2}, wa);
  const std::uint32_t b = AddScreenTriangle(scene, {2, 34}, {62, 34}, {32, 2}, wb);
  return ClassOf(scene, options, {32, 20}, {a, 0}, {b, 0});
}

TEST(Compare, IntegerTiesAreOneQuantum) {
  for (DepthFormat format : {DepthFormat::kU16, DepthFormat::kU24}) {
    const double q = DepthResolution(format, 0.9);
    EXPECT_EQ(TieClass(format, 0.9, 0.6 * q), SampleClass::kDepthTie) << ToString(format);
    EXPECT_EQ(TieClass(format, 0.9, -0.9 * q), SampleClass::kDepthTie) << ToString(format);
    EXPECT_EQ(TieClass(format, 0.9, 1.5 * q), SampleClass::kUnexplained) << ToString(format);
  }
}

TEST(Compare, FastContractTiesAddBothSurfacesBounds) {
  // Camera-facing triangles: the plane is constant, so each fast bound is
  // 2^-24 · 2|d| · (1 + 2^-6) (classify.cpp), at d and d + delta.
  const DepthFormat format = DepthFormat::kU24;
  const double d = 0.9, q = DepthResolution(format, d);
  const double bounds = std::ldexp(2.0 * (2.0 * d + 1.5 * q) * (1.0 + 1.0 / 64.0), -24);
  EXPECT_EQ(TieClass(format, d, 1.5 * q, Precision::kExact), SampleClass::kUnexplained);
  EXPECT_EQ(TieClass(format, d, 0.99 * (q + bounds), Precision::kFast), SampleClass::kDepthTie);
  EXPECT_EQ(TieClass(format, d, 1.01 * (q + bounds), Precision::kFast),
            SampleClass::kUnexplained);
}

TEST(Compare, SurfaceAtTheFarPlaneTiesWithTheClearValue) {
  // A surface within a quantum of the far plane stores the clear value and
  // fails the strict depth test; the truth, reaching exactly to far, sees it.
  struct Case {
    DepthFormat format;
    double quanta;
    SampleClass expected;
  };
  for (const Case c : {Case{DepthFormat::kU16, 0.4, SampleClass::kDepthTie},
                       Case{DepthFormat::kU16, 3.0, SampleClass::kUnexplained},
                       Case{DepthFormat::kF32, 0.4, SampleClass::kDepthTie}}) {
    RenderOptions options;
    options.depth = c.format;
    scene::Scene scene = CompareScene();
    const double d = 1.0 - c.quanta * DepthResolution(c.format, 1.0);
    const double w = test::ViewDepthOf(c.format, scene.camera, d);
    const std::uint32_t t = AddScreenTriangle(scene, {2, 34}, {62, 34}, {32, 2}, w);
    EXPECT_EQ(ClassOf(scene, options, {32, 20}, kMiss, {t, 0}), c.expected)
        << ToString(c.format) << ", " << c.quanta << " quanta";
    EXPECT_EQ(ClassOf(scene, options, {32, 20}, {t, 0}, kMiss), c.expected)
        << ToString(c.format) << ", " << c.quanta << " quanta";
  }
  // Far from the far plane a missing surface stays unexplained.
  scene::Scene scene = CompareScene();
  const std::uint32_t t = AddScreenTriangle(scene, {2, 34}, {62, 34}, {32, 2}, 5.0);
  EXPECT_EQ(ClassOf(scene, RenderOptions{}, {32, 20}, kMiss, {t, 0}), SampleClass::kUnexplained);
}

TEST(Compare, FloatTiesAreAFewSpacings) {
  for (DepthFormat format : {DepthFormat::kF32Reversed, DepthFormat::kF32}) {
    for (double d : {0.02, 0.7}) {
      const double spacing = DepthResolution(format, d);
      EXPECT_EQ(TieClass(format, d, 4.0 * spacing), SampleClass::kDepthTie) << d;
      EXPECT_EQ(TieClass(format, d, 40.0 * spacing), SampleClass::kUnexplained) << d;
    }
  }
}

TEST(Compare, NearPlaneClipEdgeIsAnEdge) {
  // A triangle crossing the near plane (one side behind the eye) in the
  // plane y = alpha (w - n) + beta w: it meets w = n on the screen row
  // y_s = (1 - beta / tan_y) / 2 · H, its clip edge, with the visible part
  // above. Without the near clip its projection would be meaningless.
  const RenderOptions options;
  const double band = Band(options.subpixel_bits);
  struct Case {
    double line_offset;  // clip row minus the sample's row, in bands
    SampleClass raster_only, truth_only;
  };
  for (const Case c : {Case{0.5, SampleClass::kEdge, SampleClass::kEdge},
                       Case{-0.5, SampleClass::kEdge, SampleClass::kEdge},
                       Case{3.0, SampleClass::kUnexplained, SampleClass::kUnexplained}}) {
    scene::Scene scene = CompareScene();
    const double n = scene.camera.near;
    const double tan_y = test::Basis(scene).tan_y;
    const double y_line = 18.5 + c.line_offset * band;
    const double beta = tan_y * (1.0 - 2.0 * y_line / scene.height);
    const double alpha = 0.2;
    const auto at = [&](double x, double w) {
      return glm::dvec3(x, alpha * (w - n) + beta * w, -w);
    };
    const std::uint32_t t = AddExactTriangle(scene, at(-5.0, -1.0), at(5.0, -1.0), at(0.0, 10.0));
    EXPECT_EQ(ClassOf(scene, options, {32, 18}, {t, 0}, kMiss), c.raster_only) << c.line_offset;
    EXPECT_EQ(ClassOf(scene, options, {32, 18}, kMiss, {t, 0}), c.truth_only) << c.line_offset;
  }
}

}  // namespace
}  // namespace tessera
