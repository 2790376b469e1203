// Scene file tests: defaults, the row-major matrix convention (a translation
// moves the mesh where expected), mesh sharing, relative mesh paths, and
// strict errors for malformed JSON, unknown keys, wrong types and bad values.
#include "scene_test_util.h"

namespace tessera::scene {
namespace {

using testing::TempDir;

Scene LoadText(const TempDir& dir, const std::string& json, LoadOptions options = {}) {
  const auto path = dir / "scene.json";
  testing::WriteText(path, json);
  Stats stats;
  return LoadScene(path, options, stats);
}

TEST(SceneFile, DefaultsAreTheCanonicalCameraAndFullHd) {
  TempDir dir;
  const Scene s = LoadText(dir, R"({"meshes": [{"generate": {"kind": "cube"}}]})");
  EXPECT_EQ(s.width, 1920);
  EXPECT_EQ(s.height, 1080);
  EXPECT_EQ(s.camera.eye, glm::dvec3(0, 0.6, 3));
  EXPECT_EQ(s.camera.target, glm::dvec3(0, 0, 0));
  EXPECT_EQ(s.camera.up, glm::dvec3(0, 1, 0));
  EXPECT_EQ(s.camera.fov_y_deg, 45.0);
  EXPECT_EQ(s.camera.near, 0.1);
  EXPECT_EQ(s.camera.far, 100.0);
  ASSERT_EQ(s.instances.size(), 1u);
  EXPECT_EQ(s.instances[0].model, glm::dmat4(1.0));
  EXPECT_EQ(s.instances[0].material.opacity, 1.0f);
  EXPECT_EQ(s.meshes[0].num_triangles(), 12u);
  // Missing camera keys keep their defaults individually.
  const Scene partial = LoadText(dir, R"({"camera": {"fov_y_deg": 60, "eye": [0, 0, 5]},
      "image": {"width": 64}, "meshes": [{"generate": {"kind": "cube"}}]})");
  EXPECT_EQ(partial.camera.fov_y_deg, 60.0);
  EXPECT_EQ(partial.camera.eye, glm::dvec3(0, 0, 5));
  EXPECT_EQ(partial.camera.far, 100.0);
  EXPECT_EQ(partial.width, 64);
  EXPECT_EQ(partial.height, 1080);
}

TEST(SceneFile, MatrixIsRowMajorAndTranslationMovesTheMesh) {
  TempDir dir;
  const Scene s = LoadText(dir, R"({"meshes": [{"generate": {"kind": "cube"},
      "matrix": [2, 0, 0, 5,   0, 1, 0, -3,   0, 0, 1, 0.5,   0, 0, 0, 1]}]})");
  const glm::dmat4& m = s.instances[0].model;
  const Mesh& cube = s.meshes[0];
  for (std::size_t v = 0; v < cube.num_vertices(); ++v) {
    const glm::dvec4 p = m * glm::dvec4(cube.x[v], cube.y[v], cube.z[v], 1.0);
    EXPECT_EQ(p.x, 2.0 * cube.x[v] + 5.0);
    EXPECT_EQ(p.y, cube.y[v] - 3.0);
    EXPECT_EQ(p.z, cube.z[v] + 0.5);
    EXPECT_EQ(p.w, 1.0);
  }
  // A rotation's rows: row 0 = (0, -1, 0, 0) maps +y to -x.
  const Scene r = LoadText(dir, R"({"meshes": [{"generate": {"kind": "plane"},
      "matrix": [0, -1, 0, 0,  1, 0, 0, 0,  0, 0, 1, 0,  0, 0, 0, 1]}]})");
  const glm::dvec4 y = r.instances[0].model * glm::dvec4(0, 1, 0, 1);
  EXPECT_EQ(glm::dvec3(y), glm::dvec3(-1, 0, 0));
}

TEST(SceneFile, IdenticalSourcesShareOneMesh) {
  TempDir dir;
  WritePly(Generate({"cube", 0, 1}), dir / "box.ply");
  std::filesystem::create_directories(dir / "sub");
  const Scene s = LoadText(dir, R"({"meshes": [
      {"generate": {"kind": "sphere", "triangles": 500}},
      {"file": "box.ply", "material": {"color": [1, 0, 0]}},
      {"generate": {"kind": "sphere", "triangles": 500, "seed": 9}},
      {"file": "sub/../box.ply"},
      {"generate": {"kind": "soup", "triangles": 10, "seed": 1}},
      {"generate": {"kind": "soup", "triangles": 10, "seed": 2}},
      {"generate": {"kind": "sphere", "triangles": 600}}]})");
  ASSERT_EQ(s.instances.size(), 7u);
  EXPECT_EQ(s.meshes.size(), 5u);  // sphere 500, box, soup 1, soup 2, sphere 600
  EXPECT_EQ(s.instances[0].mesh, s.instances[2].mesh);  // the seed does not affect spheres
  EXPECT_EQ(s.instances[1].mesh, s.instances[3].mesh);
  EXPECT_NE(s.instances[4].mesh, s.instances[5].mesh);
  EXPECT_NE(s.instances[0].mesh, s.instances[6].mesh);
  EXPECT_EQ(s.instances[1].material.color, glm::vec3(1, 0, 0));
  EXPECT_EQ(s.meshes[s.instances[1].mesh].num_triangles(), 12u);
}

TEST(SceneFile, StatsCountUniqueMeshesAndInstances) {
  TempDir dir;
  testing::WriteText(dir / "s.json", R"({"meshes": [{"generate": {"kind": "cube"}},
      {"generate": {"kind": "cube"}}, {"generate": {"kind": "plane"}}]})");
  Stats stats;
  LoadScene(dir / "s.json", {}, stats);
  EXPECT_EQ(stats.counts["load.meshes"], 2);
  EXPECT_EQ(stats.counts["load.instances"], 3);
  EXPECT_EQ(stats.counts["load.triangles"], 14);
  EXPECT_EQ(stats.counts["load.vertices"], 12);
  EXPECT_TRUE(stats.timings_ms.count("load"));
}

TEST(SceneFile, MalformedJsonNamesFileLineAndColumn) {
  TempDir dir;
  EXPECT_ERROR(LoadText(dir, "{\n  \"meshes\": [\n    {\"generate\": {\"kind\": cube}}]}"),
               "scene.json", "invalid JSON", "line 3");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": [)"), "scene.json", "invalid JSON");
  EXPECT_ERROR(LoadText(dir, R"([1, 2])"), "scene.json", "must be an object");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": [], "meshes": []})"), "duplicate key 'meshes'");
  Stats stats;
  EXPECT_ERROR(LoadScene(dir / "absent.json", {}, stats), "absent.json", "file not found");
}

TEST(SceneFile, UnknownKeysAreErrorsAtEveryLevel) {
  TempDir dir;
  const std::string cube = R"({"generate": {"kind": "cube"}})";
  EXPECT_ERROR(LoadText(dir, R"({"shade": "flat", "meshes": [)" + cube + "]}"), "scene.json",
               "unknown key 'shade' at the top level (expected camera, image, meshes, lights, "
               "ambient, shading, method, precision, samples, abuffer_budget, abuffer_order)");
  EXPECT_ERROR(LoadText(dir, R"({"camera": {"fov": 40}, "meshes": [)" + cube + "]}"),
               "unknown key 'fov' in camera", "fov_y_deg");
  EXPECT_ERROR(LoadText(dir, R"({"image": {"w": 4}, "meshes": [)" + cube + "]}"),
               "unknown key 'w' in image");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": [)" + cube + R"(, {"generate": {"kind": "cube"},
      "material": {"colour": [1, 1, 1]}}]})"),
               "scene.json: unknown key 'colour' in meshes[1].material (expected color, opacity, ka, "
               "kd, ks, shininess)");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": [{"generate": {"kind": "cube", "size": 2}}]})"),
               "unknown key 'size' in meshes[0].generate");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": [{"generate": {"kind": "cube"}, "name": "a"}]})"),
               "unknown key 'name' in meshes[0]");
}

TEST(SceneFile, TypeErrorsNameTheKey) {
  TempDir dir;
  const std::string meshes = R"(, "meshes": [{"generate": {"kind": "cube"}}]})";
  EXPECT_ERROR(LoadText(dir, R"({"camera": {"fov_y_deg": "45"})" + meshes),
               "camera.fov_y_deg must be a number");
  EXPECT_ERROR(LoadText(dir, R"({"camera": {"eye": [0, 1]})" + meshes),
               "camera.eye must be an array of 3 numbers");
  EXPECT_ERROR(LoadText(dir, R"({"image": {"width": 10.5})" + meshes),
               "image.width must be an integer");
  EXPECT_ERROR(LoadText(dir, R"({"camera": {"near": 1e999})" + meshes), "number overflow", "1e999");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": {"generate": 1}})"), "meshes must be an array");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": [{"generate": {"kind": 3}}]})"),
               "meshes[0].generate.kind must be a string");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": [{"generate": {"kind": "cube"}, "matrix": [1, 2]}]})"),
               "meshes[0].matrix must be an array of 16 numbers");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": [{"generate": {"kind": "cube"},
      "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,1,1]}]})"), "meshes[0].matrix must be affine");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": [{"generate": {"kind": "cube"},
      "material": {"opacity": 2}}]})"), "meshes[0].material.opacity");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": [{"file": 7}]})"), "meshes[0].file");
}

TEST(SceneFile, BadValuesAreRejected) {
  TempDir dir;
  const std::string meshes = R"(, "meshes": [{"generate": {"kind": "cube"}}]})";
  EXPECT_ERROR(LoadText(dir, R"({"image": {"width": 0})" + meshes), "scene.json", "image.width");
  EXPECT_ERROR(LoadText(dir, R"({"image": {"height": -1080})" + meshes), "image.height");
  EXPECT_ERROR(LoadText(dir, R"({"image": {"width": 100000})" + meshes), "image.width");
  EXPECT_ERROR(LoadText(dir, R"({"camera": {"near": 10, "far": 5})" + meshes), "camera.far");
  EXPECT_ERROR(LoadText(dir, R"({"camera": {"near": 5, "far": 5})" + meshes), "camera.far");
  EXPECT_ERROR(LoadText(dir, R"({"camera": {"near": 0})" + meshes), "camera.near");
  EXPECT_ERROR(LoadText(dir, R"({"camera": {"near": -1})" + meshes), "camera.near");
  EXPECT_ERROR(LoadText(dir, R"({"camera": {"fov_y_deg": 0})" + meshes), "camera.fov_y_deg");
  EXPECT_ERROR(LoadText(dir, R"({"camera": {"fov_y_deg": 180})" + meshes), "camera.fov_y_deg");
  EXPECT_ERROR(LoadText(dir, R"({"camera": {"eye": [1, 2, 3], "target": [1, 2, 3]})" + meshes),
               "same point");
  EXPECT_ERROR(LoadText(dir, R"({"camera": {"up": [0, -0.6, -3]})" + meshes), "parallel");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": []})"), "scene.json", "scene has no meshes");
  EXPECT_ERROR(LoadText(dir, R"({"camera": {}})"), "missing required key 'meshes'");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": [{}]})"), "exactly one of 'file' and 'generate'");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": [{"generate": {"kind": "teapot"}}]})"),
               "meshes[0].generate", "unknown generate kind 'teapot'");
  EXPECT_ERROR(LoadText(dir, R"({"meshes": [{"file": "gone.ply"}]})"), "scene.json",
               "meshes[0].file", "gone.ply", "file not found");
}

TEST(SceneFile, NonFiniteMeshFailsUnlessDropped) {
  TempDir dir;
  Mesh m = Generate({"cube", 0, 1});
  m.y[5] = NAN;
  WritePly(m, dir / "bad.ply");
  const std::string json = R"({"meshes": [{"file": "bad.ply"}]})";
  EXPECT_ERROR(LoadText(dir, json), "bad.ply", "vertex 5 has a non-finite position");
  testing::WriteText(dir / "scene.json", json);
  Stats stats;
  const Scene s = LoadScene(dir / "scene.json", LoadOptions{true}, stats);
  std::int64_t using5 = 0;
  for (std::size_t t = 0; t < 12; ++t) {
    using5 += m.indices[3 * t] == 5 || m.indices[3 * t + 1] == 5 || m.indices[3 * t + 2] == 5;
  }
  EXPECT_EQ(stats.counts["load.dropped_nonfinite"], using5);
  EXPECT_EQ(s.meshes[0].num_triangles(), 12u - using5);
}

}  // namespace
}  // namespace tessera::scene
