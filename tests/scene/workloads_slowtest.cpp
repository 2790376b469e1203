// Slow workload tests: the scene files of the million-triangle workloads bake
// to their workload meshes, and sphere_1m is closed and outward.
#include "scene_test_util.h"
#include "workloads_check.h"

namespace tessera::scene {
namespace {

const std::filesystem::path kScenes = std::filesystem::path(TESSERA_SOURCE_DIR) / "scenes";

TEST(SceneWorkloadsSlow, LargeSceneFilesBakeToTheirWorkloadMesh) {
  for (const char* name : {"sphere_1m", "soup_1m", "terrain_2m"}) {
    SCOPED_TRACE(name);
    testing::ExpectSceneMatchesWorkload(kScenes, name);
  }
}

TEST(SceneWorkloadsSlow, SphereOneMillionIsWatertight) {
  const Mesh sphere = GenerateWorkload("sphere_1m");
  EXPECT_NEAR(static_cast<double>(sphere.num_triangles()), 1e6, 1e4);
  EXPECT_TRUE(testing::IsWatertight(sphere));
  EXPECT_GT(testing::SignedVolume(sphere), 4.18);
}

TEST(SceneWorkloadsSlow, WritePlyRoundTripsAMillionTriangles) {
  testing::TempDir dir;
  const Mesh soup = GenerateWorkload("soup_1m");
  WritePly(soup, dir / "soup.ply");
  testing::ExpectSameMesh(testing::LoadPath(dir / "soup.ply"), soup);
}

}  // namespace
}  // namespace tessera::scene
