// Scene-file rendering keys "method", "precision", "samples" and
// "abuffer_budget": read
// when given, absent otherwise, and every bad value an Error naming the file
// and the key.
#include "scene_test_util.h"

namespace tessera::scene {
namespace {

using testing::TempDir;

Scene LoadRenderingText(const TempDir& dir, const std::string& keys) {
  const auto path = dir / "scene.json";
  testing::WriteText(path, "{" + keys + R"("meshes": [{"generate": {"kind": "cube"}}]})");
  Stats stats;
  return LoadScene(path, {}, stats);
}

TEST(SceneFile, RenderingKeysAreAbsentUnlessGiven) {
  TempDir dir;
  const Scene s = LoadRenderingText(dir, "");
  EXPECT_FALSE(s.method.has_value());
  EXPECT_FALSE(s.precision.has_value());
  EXPECT_FALSE(s.samples.has_value());
  EXPECT_FALSE(s.abuffer_budget.has_value());
}

TEST(SceneFile, RenderingKeysAreRead) {
  TempDir dir;
  for (int n : {1, 2, 4, 8, 16, 32, 64}) {
    const Scene s = LoadRenderingText(dir, R"("method": "abuffer", "abuffer_budget": 24,)"
                                           R"("samples": )" + std::to_string(n) + ",");
    ASSERT_TRUE(s.method.has_value());
    EXPECT_EQ(*s.method, Method::kABuffer);
    EXPECT_EQ(s.samples.value_or(0), n);
    EXPECT_EQ(s.abuffer_budget.value_or(0), 24);
  }
  EXPECT_EQ(LoadRenderingText(dir, R"("method": "hidden-line",)").method, Method::kHiddenLine);
  EXPECT_EQ(LoadRenderingText(dir, R"("precision": "fast",)").precision, Precision::kFast);
  EXPECT_EQ(LoadRenderingText(dir, R"("precision": "exact",)").precision, Precision::kExact);
}

TEST(SceneFile, BadRenderingValuesNameTheFileAndKey) {
  TempDir dir;
  EXPECT_ERROR(LoadRenderingText(dir, R"("method": "raytrace",)"), "scene.json",
               "method must be one of zbuffer, abuffer, painter, bsp, warnock, hidden-line "
               "(got 'raytrace')");
  EXPECT_ERROR(LoadRenderingText(dir, R"("method": 1,)"), "scene.json", "method must be one of");
  EXPECT_ERROR(LoadRenderingText(dir, R"("precision": "double",)"), "scene.json",
               "precision must be one of fast, exact (got 'double')");
  for (const char* bad : {"3", "0", "-4", "128", "1e12"}) {
    EXPECT_ERROR(LoadRenderingText(dir, std::string(R"("samples": )") + bad + ","), "scene.json",
                 "use 1, 2, 4, 8, 16, 32 or 64");
  }
  EXPECT_ERROR(LoadRenderingText(dir, R"("samples": 4.5,)"), "scene.json",
               "samples must be an integer");
  EXPECT_ERROR(LoadRenderingText(dir, R"("samples": "16",)"), "scene.json", "samples");
  for (const char* bad : {"0", "1025", "-1"}) {
    EXPECT_ERROR(LoadRenderingText(dir, std::string(R"("abuffer_budget": )") + bad + ","),
                 "scene.json", "use 1..1024 fragments per pixel");
  }
}

}  // namespace
}  // namespace tessera::scene
