// Vertex normals from faces, for meshes that bring none: the lecture's
// Res = (1/n)·Σ Ni (Gouraud 1971) over unit face normals, or the area-weighted
// sum of cross products. Accumulated in double, in index order: deterministic.
#include <cmath>
#include <string>

#include <glm/glm.hpp>

#include "shade/detail/lighting.h"
#include "shade/shade.h"

namespace tessera::shade {

VertexNormals ComputeVertexNormals(const scene::Mesh& mesh, NormalWeighting weighting) {
  const std::size_t n = mesh.num_vertices();
  if (mesh.y.size() != n || mesh.z.size() != n) {
    Fail("shade", "mesh positions have " + std::to_string(n) + " x, " +
                      std::to_string(mesh.y.size()) + " y and " + std::to_string(mesh.z.size()) +
                      " z values");
  }
  std::vector<glm::dvec3> sum(n, glm::dvec3(0.0));
  for (std::size_t t = 0; t < mesh.num_triangles(); ++t) {
    const std::uint32_t* v = &mesh.indices[t * 3];
    for (int k = 0; k < 3; ++k) {
      if (v[k] >= n) {
        Fail("shade", "triangle " + std::to_string(t) + " uses vertex " + std::to_string(v[k]) +
                          " but the mesh has " + std::to_string(n) + " vertices");
      }
    }
    glm::dvec3 p[3];
    for (int k = 0; k < 3; ++k) p[k] = glm::dvec3(mesh.x[v[k]], mesh.y[v[k]], mesh.z[v[k]]);
    // |cross| is twice the area, so the raw cross product weights by area;
    // its unit vector gives every face the same vote (zero for degenerate ones).
    const glm::dvec3 cross = glm::cross(p[1] - p[0], p[2] - p[0]);
    const glm::dvec3 face = weighting == NormalWeighting::kArea ? cross : detail::Unit(cross);
    if (!std::isfinite(face.x + face.y + face.z)) continue;
    for (int k = 0; k < 3; ++k) sum[v[k]] += face;
  }
  // Res = (1/n)·Σ Ni has the direction of Σ Ni; only the direction is kept.
  VertexNormals normals;
  normals.x.resize(n);
  normals.y.resize(n);
  normals.z.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec3 unit = detail::Unit(sum[i]);
    normals.x[i] = static_cast<float>(unit.x);
    normals.y[i] = static_cast<float>(unit.y);
    normals.z[i] = static_cast<float>(unit.z);
  }
  return normals;
}

}  // namespace tessera::shade
