// The scene-file ↔ workload oracle: bakes a scene's instances (model matrix
// applied in double, rounded to float, indices offset per instance) and
// compares the result with GenerateWorkload(name).
#pragma once

#include "scene_test_util.h"

namespace tessera::scene::testing {

inline void ExpectSceneMatchesWorkload(const std::filesystem::path& scenes,
                                       const std::string& name,
                                       const std::filesystem::path& workdir = {}) {
  Stats stats;
  const Scene scene = LoadScene(scenes / (name + ".json"), {}, stats);
  const auto cwd = std::filesystem::current_path();
  if (!workdir.empty()) std::filesystem::current_path(workdir);
  const Mesh workload = GenerateWorkload(name);
  if (!workdir.empty()) std::filesystem::current_path(cwd);
  std::size_t vertex = 0, triangle = 0;
  for (const Instance& instance : scene.instances) {
    const Mesh& mesh = scene.meshes[instance.mesh];
    ASSERT_LE(vertex + mesh.num_vertices(), workload.num_vertices());
    for (std::size_t v = 0; v < mesh.num_vertices(); ++v, ++vertex) {
      const glm::dvec4 p = instance.model * glm::dvec4(mesh.x[v], mesh.y[v], mesh.z[v], 1.0);
      const double tolerance = 1e-6 * std::max(1.0, glm::length(glm::dvec3(p)));
      ASSERT_NEAR(workload.x[vertex], p.x, tolerance) << vertex;
      ASSERT_NEAR(workload.y[vertex], p.y, tolerance) << vertex;
      ASSERT_NEAR(workload.z[vertex], p.z, tolerance) << vertex;
    }
    const std::size_t base = vertex - mesh.num_vertices();
    for (std::size_t i = 0; i < mesh.indices.size(); ++i) {
      ASSERT_EQ(workload.indices[3 * triangle + i], base + mesh.indices[i]);
    }
    triangle += mesh.num_triangles();
  }
  EXPECT_EQ(vertex, workload.num_vertices());
  EXPECT_EQ(triangle, workload.num_triangles());
}

}  // namespace tessera::scene::testing
