// Raster against truth on the scene files of the numerical extremes at their
// full size, every depth format, with and without backface culling: zero
// unexplained samples. Also the cost of the comparison itself on soup_1m at
// 1080p, which must stay well under a second.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "compare/compare.h"
#include "compare/diagnostics.h"
#include "raster/raster.h"
#include "truth/truth.h"

namespace tessera {
namespace {

scene::Scene Load(const std::string& name) {
  Stats stats;
  scene::LoadOptions load;
  load.drop_nonfinite = true;  // the degenerate scene carries NaN/Inf vertices on purpose
  return scene::LoadScene(std::string(TESSERA_SOURCE_DIR) + "/scenes/" + name + ".json", load,
                          stats);
}

struct Frames {
  VisibilityBuffer raster, truth;
};

Frames Render(const scene::Scene& scene, const RenderOptions& options) {
  Frames f;
  Stats stats;
  raster::RasterizeReference(scene, options, SamplePattern::Center(), f.raster, stats);
  truth::Tracer tracer(scene, options, stats);
  tracer.Trace(SamplePattern::Center(), (options.cull & kCullBackface) != 0, f.truth, stats);
  return f;
}

class ExtremeScene : public ::testing::TestWithParam<const char*> {};

TEST_P(ExtremeScene, EveryMismatchIsExplained) {
  const scene::Scene scene = Load(GetParam());
  for (DepthFormat format :
       {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU24, DepthFormat::kU16}) {
    for (std::uint32_t cull : {std::uint32_t{kCullFrustum}, kCullFrustum | kCullBackface}) {
      for (Precision precision : {Precision::kFast, Precision::kExact}) {
        RenderOptions options;
        options.depth = format;
        options.cull = cull;
        options.precision = precision;
        const Frames f = Render(scene, options);
        const compare::Report r = compare::CompareBuffers(f.raster, f.truth, scene, options);
        std::printf(
            "%s %s %s cull %s: edge %lld, tie %lld (largest %.2f of the resolution), "
            "unexplained %lld\n",
            GetParam(), std::string(ToString(format)).c_str(),
            std::string(ToString(precision)).c_str(), CullToString(cull).c_str(),
            static_cast<long long>(r.edge), static_cast<long long>(r.depth_tie),
            test::LargestTie(scene, options, f.raster, f.truth, r),
            static_cast<long long>(r.unexplained));
        test::ExplainUnexplained(scene, options, f.raster, f.truth, r, 3);
        EXPECT_EQ(r.unexplained, 0) << ToString(format) << " " << ToString(precision)
                                    << ", cull " << CullToString(cull);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Compare, ExtremeScene,
                         ::testing::Values("near_far_1e9", "far_offset", "slivers", "near_crossing",
                                           "guard_band", "coplanar", "degenerate",
                                           "spheres_overlap", "cube"));

// The comparison's time is printed, not gated (a shared machine's timing is
// a benchmark's to report); gated is its answer on a million overlapping
// triangles.
TEST(Compare, Soup1mAt1080pHasNoUnexplainedMismatch) {
  const scene::Scene scene = Load("soup_1m");
  const RenderOptions options;
  const Frames f = Render(scene, options);
  const auto start = std::chrono::steady_clock::now();
  const compare::Report r = compare::CompareBuffers(f.raster, f.truth, scene, options);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::printf("soup_1m 1080p: compare %.1f ms, %lld mismatches\n", ms,
              static_cast<long long>(r.samples - r.agree));
  EXPECT_EQ(r.unexplained, 0);
}

}  // namespace
}  // namespace tessera
