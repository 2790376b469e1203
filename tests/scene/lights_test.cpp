// Scene-file lighting keys: lights (directional/point, world/camera space),
// ambient, shading, and material ka/kd/ks/shininess; their defaults keep the
// camera-relative light, and every bad value is an Error naming its key.
#include "scene_test_util.h"

namespace tessera::scene {
namespace {

using testing::TempDir;

Scene LoadText(const TempDir& dir, const std::string& json) {
  const auto path = dir / "scene.json";
  testing::WriteText(path, json);
  Stats stats;
  return LoadScene(path, {}, stats);
}

const std::string kMeshes = R"("meshes": [{"generate": {"kind": "cube"}}])";

TEST(SceneFile, LightingDefaultsAreTheCameraLightAndPlainMaterials) {
  TempDir dir;
  const Scene s = LoadText(dir, "{" + kMeshes + "}");
  ASSERT_EQ(s.lights.size(), 1u);
  EXPECT_EQ(s.lights[0].space, Light::Space::kCamera);
  EXPECT_EQ(s.lights[0].kind, Light::Kind::kDirectional);
  // Ambient plus the light's intensity is 1: a face turned to it shows its colour.
  EXPECT_DOUBLE_EQ(s.ambient.x + s.lights[0].intensity * s.lights[0].color.x, 1.0);
  EXPECT_TRUE(s.shading.empty());
  const Material& m = s.instances[0].material;
  EXPECT_EQ(m.ka, 1.0f);
  EXPECT_EQ(m.kd, 1.0f);
  EXPECT_EQ(m.ks, 0.0f);
}

TEST(SceneFile, LightsAmbientShadingAndMaterialsAreRead) {
  TempDir dir;
  const Scene s = LoadText(dir, R"({"shading": "phong", "ambient": [0.1, 0.2, 0.3],
    "lights": [{"type": "directional", "direction": [0, -1, 0], "intensity": 2},
               {"type": "point", "position": [1, 2, 3], "color": [1, 0.5, 0],
                "space": "camera"}],
    "meshes": [{"generate": {"kind": "cube"},
                "material": {"ka": 0.5, "kd": 0.25, "ks": 0.75, "shininess": 64}}]})");
  EXPECT_EQ(s.shading, "phong");
  EXPECT_EQ(s.ambient, glm::dvec3(0.1, 0.2, 0.3));
  ASSERT_EQ(s.lights.size(), 2u);
  EXPECT_EQ(s.lights[0].kind, Light::Kind::kDirectional);
  EXPECT_EQ(s.lights[0].space, Light::Space::kWorld);
  EXPECT_EQ(s.lights[0].direction, glm::dvec3(0, -1, 0));
  EXPECT_EQ(s.lights[0].intensity, 2.0);
  EXPECT_EQ(s.lights[1].kind, Light::Kind::kPoint);
  EXPECT_EQ(s.lights[1].space, Light::Space::kCamera);
  EXPECT_EQ(s.lights[1].position, glm::dvec3(1, 2, 3));
  EXPECT_EQ(s.lights[1].color, glm::dvec3(1, 0.5, 0));
  const Material& m = s.instances[0].material;
  EXPECT_EQ(m.ka, 0.5f);
  EXPECT_EQ(m.kd, 0.25f);
  EXPECT_EQ(m.ks, 0.75f);
  EXPECT_EQ(m.shininess, 64.0f);
  EXPECT_TRUE(LoadText(dir, R"({"lights": [], )" + kMeshes + "}").lights.empty());
}

TEST(SceneFile, BadLightingValuesNameTheKey) {
  TempDir dir;
  const std::string m = ", " + kMeshes + "}";
  EXPECT_ERROR(LoadText(dir, R"({"shading": "toon")" + m), "scene.json",
               "shading must be one of none, ambient, flat, gouraud, phong (got 'toon')");
  EXPECT_ERROR(LoadText(dir, R"({"shading": 3)" + m), "shading must be one of");
  EXPECT_ERROR(LoadText(dir, R"({"lights": {})" + m), "lights must be an array");
  EXPECT_ERROR(LoadText(dir, R"({"lights": [{"direction": [0, 1, 0]}])" + m),
               "lights[0] needs a 'type'");
  EXPECT_ERROR(LoadText(dir, R"({"lights": [{"type": "spot", "direction": [0, 1, 0]}])" + m),
               "lights[0].type must be one of directional, point");
  EXPECT_ERROR(LoadText(dir, R"({"lights": [{"type": "point"}])" + m),
               "lights[0] needs a 'position'");
  EXPECT_ERROR(LoadText(dir, R"({"lights": [{"type": "point", "position": [0, 0, 0],
      "direction": [0, 1, 0]}])" + m), "point light has no 'direction'");
  EXPECT_ERROR(LoadText(dir, R"({"lights": [{"type": "directional", "direction": [0, 0, 0]}])" +
                                 m),
               "lights[0].direction must not be zero");
  EXPECT_ERROR(LoadText(dir, R"({"lights": [{"type": "directional", "direction": [0, 1, 0],
      "intensity": -1}])" + m), "lights[0].intensity must not be negative");
  EXPECT_ERROR(LoadText(dir, R"({"lights": [{"type": "directional", "direction": [0, 1, 0],
      "space": "object"}])" + m), "lights[0].space must be one of world, camera");
  EXPECT_ERROR(LoadText(dir, R"({"lights": [{"type": "directional", "direction": [0, 1, 0],
      "colour": [1, 1, 1]}])" + m), "unknown key 'colour' in lights[0]");
  EXPECT_ERROR(LoadText(dir, R"({"ambient": [0, -1, 0])" + m), "ambient must not be negative");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": [{"generate": {"kind": "cube"},
      "material": {"ks": -0.5}}]})"), "meshes[0].material.ks must not be negative");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": [{"generate": {"kind": "cube"},
      "material": {"shininess": 1e40}}]})"), "meshes[0].material.shininess must be at most");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": [{"generate": {"kind": "cube"},
      "material": {"kd": "1"}}]})"), "meshes[0].material.kd must be a number");
}

}  // namespace
}  // namespace tessera::scene
