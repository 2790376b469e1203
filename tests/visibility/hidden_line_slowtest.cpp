// Hidden-line removal on the canonical scenes where it applies (docs/
// visibility.md): `tessera verify --method hidden-line` at 480x270 must leave
// no edge sample unexplained against Embree, with hidden pieces checked too.
#include <gtest/gtest.h>

#include <string>

#include "api/api.h"

namespace tessera {
namespace {

class HiddenLineScene : public ::testing::TestWithParam<const char*> {};

TEST_P(HiddenLineScene, VerifiesWithNoUnexplainedEdgeSamples) {
  Stats stats;
  scene::Scene s = scene::LoadScene(
      std::string(TESSERA_SOURCE_DIR) + "/scenes/" + GetParam() + ".json", {}, stats);
  s.width = 480;
  s.height = 270;
  RenderOptions o;
  o.method = Method::kHiddenLine;
  const api::Verification v = api::Verify(s, o);
  EXPECT_EQ(v.report.unexplained, 0)
      << "agree " << v.report.agree << ", edge " << v.report.edge << ", depth_tie "
      << v.report.depth_tie;
  EXPECT_GT(v.report.agree, v.report.samples * 8 / 10);
  EXPECT_GT(v.stats.counts.at("hidden_line.checked.visible"), 0);
}

INSTANTIATE_TEST_SUITE_P(HiddenLine, HiddenLineScene,
                         ::testing::Values("cube", "sphere_100k", "bunny"));

}  // namespace
}  // namespace tessera
