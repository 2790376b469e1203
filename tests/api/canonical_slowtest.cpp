// The foundation's acceptance scenes at their full 1920×1080: zero
// unexplained samples against Embree, under both precision contracts.
#include <gtest/gtest.h>

#include "api/api.h"

namespace tessera {
namespace {

class CanonicalScene : public ::testing::TestWithParam<const char*> {};

TEST_P(CanonicalScene, VerifiesWithNoUnexplainedSamples) {
  Stats stats;
  const scene::Scene s = scene::LoadScene(
      std::string(TESSERA_SOURCE_DIR) + "/scenes/" + GetParam() + ".json", {}, stats);
  ASSERT_EQ(s.width, 1920);
  ASSERT_EQ(s.height, 1080);
  for (Precision precision : {Precision::kFast, Precision::kExact}) {
    RenderOptions options;
    options.precision = precision;
    const api::Verification v = api::Verify(s, options);
    EXPECT_EQ(v.report.unexplained, 0) << ToString(precision) << ": edge " << v.report.edge
                                       << ", depth_tie " << v.report.depth_tie;
    EXPECT_EQ(v.report.samples, 1920 * 1080);
  }
}

INSTANTIATE_TEST_SUITE_P(Api, CanonicalScene,
                         ::testing::Values("demo", "cube", "sphere_100k", "soup_1m",
                                           "terrain_2m"));

}  // namespace
}  // namespace tessera
