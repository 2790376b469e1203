// The shading frame (lights, vertex normals, per-instance matrices) and the
// triangles SurfaceShader builds on a cache miss, in double, in one fixed
// order: every caller gets the same colour for the same surface point.
#include "shade/detail/shader.h"

#include <array>
#include <string>

namespace tessera::shade::detail {
namespace {

constexpr std::string_view kWhere = "shade";

}  // namespace

ShadingFrame MakeShadingFrame(const scene::Scene& scene, const ShadeOptions& options) {
  ShadingFrame frame;
  frame.scene = &scene;
  frame.view = scene::ViewMatrix(scene.camera);
  frame.shading = options.shading;
  const bool lit = options.shading != Shading::kNone && options.shading != Shading::kAmbient;
  if (lit) frame.rig = MakeLightRig(scene);
  frame.computed.resize(scene.meshes.size());
  for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
    const scene::Mesh& mesh = scene.meshes[m];
    if (!NeedsBarycentrics(options.shading)) continue;  // the models with vertex normals
    if (!mesh.has_normals()) {
      frame.computed[m] = ComputeVertexNormals(mesh, options.normals);
    } else if (mesh.nx.size() != mesh.num_vertices() || mesh.ny.size() != mesh.num_vertices() ||
               mesh.nz.size() != mesh.num_vertices()) {
      Fail(kWhere, "mesh data " + std::to_string(m) + " has " + std::to_string(mesh.nx.size()) +
                       " normals for " + std::to_string(mesh.num_vertices()) + " vertices");
    }
  }
  for (const scene::Instance& instance : scene.instances) {
    InstanceFrame f;
    f.reflectance = ToReflectance(instance.material);
    f.normal_matrix = glm::transpose(glm::inverse(glm::dmat3(instance.model)));
    if (instance.mesh < scene.meshes.size()) {
      f.mesh = &scene.meshes[instance.mesh];
      const bool own = f.mesh->has_normals();
      const VertexNormals& c = frame.computed[instance.mesh];
      f.nx = own ? f.mesh->nx.data() : c.x.data();
      f.ny = own ? f.mesh->ny.data() : c.y.data();
      f.nz = own ? f.mesh->nz.data() : c.z.data();
    }
    frame.instances.push_back(f);
  }
  return frame;
}

void SurfaceShader::FailMesh(const std::string& name, std::uint32_t mesh_id) const {
  Fail(kWhere, name + " shows mesh " + std::to_string(mesh_id) + " but the scene has " +
                   std::to_string(frame_.instances.size()) + " meshes");
}

void SurfaceShader::FailMissingMesh(std::uint32_t mesh_id) const {
  Fail(kWhere, "mesh " + std::to_string(mesh_id) + " places mesh data " +
                   std::to_string(frame_.scene->instances[mesh_id].mesh) +
                   " but the scene loaded " + std::to_string(frame_.scene->meshes.size()));
}

void SurfaceShader::FailTriangle(const std::string& name, std::uint32_t mesh_id,
                                 std::uint32_t prim_id) const {
  Fail(kWhere, name + " shows triangle " + std::to_string(prim_id) + " of mesh " +
                   std::to_string(mesh_id) + ", which has " +
                   std::to_string(frame_.instances[mesh_id].mesh->num_triangles()) +
                   " triangles");
}

void SurfaceShader::FailBarycentrics(const std::string& name) {
  Fail(kWhere, name + " has non-finite barycentrics");
}

void SurfaceShader::FailShading() const {
  Fail(kWhere, "unknown shading model " + std::to_string(static_cast<int>(frame_.shading)));
}

void SurfaceShader::Build(std::uint32_t mesh_id, std::uint32_t prim_id, ShadedTriangle& t) const {
  const InstanceFrame& f = frame_.instances[mesh_id];
  const scene::Mesh& mesh = *f.mesh;
  const glm::dmat4& model = frame_.scene->instances[mesh_id].model;
  std::uint32_t v[3];
  for (int k = 0; k < 3; ++k) {
    v[k] = mesh.indices[std::size_t{prim_id} * 3 + k];
    if (v[k] >= mesh.num_vertices() || v[k] >= mesh.y.size() || v[k] >= mesh.z.size()) {
      Fail(kWhere, "triangle " + std::to_string(prim_id) + " of mesh " + std::to_string(mesh_id) +
                       " uses vertex " + std::to_string(v[k]) + " but the mesh has " +
                       std::to_string(mesh.num_vertices()));
    }
    t.p[k] = glm::dvec3(model * glm::dvec4(mesh.x[v[k]], mesh.y[v[k]], mesh.z[v[k]], 1.0));
  }
  // Two-sided lighting: the side facing the eye is the one lit. The plane
  // test uses a corner, so it agrees with backface culling for the face.
  t.face = Unit(glm::cross(t.p[1] - t.p[0], t.p[2] - t.p[0]));
  const double side = glm::dot(t.face, frame_.rig.eye - t.p[0]) < 0.0 ? -1.0 : 1.0;
  t.face *= side;
  const Reflectance& m = f.reflectance;
  if (frame_.shading == Shading::kFlat) {
    // Bouknight 1970: one evaluation per face, at its centroid.
    const glm::dvec3 centroid = (t.p[0] + t.p[1] + t.p[2]) / 3.0;
    t.colour[0] = Illuminate(frame_.rig, m, centroid, t.face);
    return;
  }
  std::array<glm::dvec3, 3> view_vertices;
  for (int k = 0; k < 3; ++k) view_vertices[k] = glm::dvec3(frame_.view * glm::dvec4(t.p[k], 1.0));
  t.bary = scene::RayBarycentrics(view_vertices);
  for (int k = 0; k < 3; ++k) {
    const glm::dvec3 object(f.nx[v[k]], f.ny[v[k]], f.nz[v[k]]);
    t.n[k] = Unit(f.normal_matrix * object) * side;
    if (t.n[k] == glm::dvec3(0.0)) t.n[k] = t.face;  // no usable vertex normal
  }
  if (frame_.shading != Shading::kGouraud) return;
  // Unit() of the stored unit normal is what Phong computes at a vertex
  // (1·n + 0·n' + 0·n''), so the two models agree there bit for bit.
  for (int k = 0; k < 3; ++k) {
    t.colour[k] = Illuminate(frame_.rig, m, t.p[k], Unit(t.n[k]));
  }
}

}  // namespace tessera::shade::detail
