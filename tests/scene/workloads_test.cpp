// Workload tests: every scenes/<workload>.json, baked here instance by
// instance, is the same geometry as GenerateWorkload(<workload>); the names
// and errors; the degenerate scene's documented failure and drop mode; the
// committed bunny. Workloads above ~0.5M triangles are in the slow tests.
#include <algorithm>

#include "scene_test_util.h"
#include "workloads_check.h"

namespace tessera::scene {
namespace {

const std::filesystem::path kScenes = std::filesystem::path(TESSERA_SOURCE_DIR) / "scenes";

TEST(SceneWorkloads, NamesAreTheCanonicalSet) {
  const std::vector<std::string> names = WorkloadNames();
  for (const char* expected :
       {"cube", "sphere_100k", "sphere_1m", "sphere_4m", "soup_1m", "terrain_2m", "terrain_8m",
        "terrain_134m", "spheres_overlap", "glass", "glass_cross", "bunny", "near_far_1e9",
        "far_offset", "slivers", "near_crossing", "guard_band", "coplanar", "degenerate"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
    EXPECT_TRUE(std::filesystem::exists(kScenes / (std::string(expected) + ".json")))
        << expected;
  }
  EXPECT_ERROR(GenerateWorkload("teapot"), "teapot", "sphere_100k", "degenerate");
  EXPECT_ERROR(GenerateWorkload("demo"), "demo");
}

TEST(SceneWorkloads, SmallSceneFilesBakeToTheirWorkloadMesh) {
  for (const char* name :
       {"cube", "sphere_100k", "spheres_overlap", "glass", "glass_cross", "near_far_1e9",
        "far_offset", "slivers", "near_crossing", "guard_band", "coplanar"}) {
    SCOPED_TRACE(name);
    testing::ExpectSceneMatchesWorkload(kScenes, name);
  }
}

TEST(SceneWorkloads, CanonicalCameras) {
  Stats stats;
  const Scene cube = LoadScene(kScenes / "cube.json", {}, stats);
  EXPECT_EQ(cube.camera.eye, glm::dvec3(0, 0.6, 3));
  EXPECT_EQ(cube.width, 1920);
  EXPECT_EQ(cube.height, 1080);
  const Scene far = LoadScene(kScenes / "near_far_1e9.json", {}, stats);
  EXPECT_EQ(far.camera.near, 1e-4);
  EXPECT_EQ(far.camera.far, 1e5);
  const Scene demo = LoadScene(kScenes / "demo.json", {}, stats);
  ASSERT_EQ(demo.instances.size(), 2u);
  // The sphere sits left of the cube and they differ in colour.
  EXPECT_LT(demo.instances[0].model[3][0], 0.0);
  EXPECT_GT(demo.instances[1].model[3][0], 0.0);
  EXPECT_NE(demo.instances[0].material.color, demo.instances[1].material.color);
  const Scene glass = LoadScene(kScenes / "glass.json", {}, stats);
  EXPECT_EQ(glass.meshes.size(), 1u);  // one sphere, four instances
  EXPECT_EQ(glass.instances.back().material.opacity, 0.3f);
}

TEST(SceneWorkloads, DegenerateSceneFailsUnlessNonFiniteTrianglesAreDropped) {
  Stats stats;
  EXPECT_ERROR(LoadScene(kScenes / "degenerate.json", {}, stats), "degenerate.json",
               "degenerate.ply", "vertex 5 has a non-finite position (nan, 0, 1)");
  Stats drop_stats;
  const Scene s = LoadScene(kScenes / "degenerate.json", LoadOptions{true}, drop_stats);
  EXPECT_EQ(drop_stats.counts["load.dropped_nonfinite"], 3);
  ASSERT_EQ(s.meshes.size(), 2u);
  EXPECT_EQ(s.meshes[1].num_triangles(), 4u);
  const Mesh baked = GenerateWorkload("degenerate");
  testing::ExpectSameMesh(baked, s.meshes[0]);
}

TEST(SceneWorkloads, BunnyIsARealScan) {
  Stats stats;
  const Mesh bunny = LoadMesh(kScenes / "meshes" / "bunny.ply", {}, stats);
  EXPECT_GE(bunny.num_triangles(), 70000u);
  EXPECT_LE(bunny.num_triangles(), 1000000u);
  const auto cwd = std::filesystem::current_path();
  std::filesystem::current_path(TESSERA_SOURCE_DIR);
  const Mesh workload = GenerateWorkload("bunny");
  std::filesystem::current_path(cwd);
  EXPECT_EQ(workload.num_triangles(), bunny.num_triangles());
  testing::ExpectSceneMatchesWorkload(kScenes, "bunny", TESSERA_SOURCE_DIR);
}

}  // namespace
}  // namespace tessera::scene
