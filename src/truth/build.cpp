// Tracer construction: validates the scene, copies every instance's vertices
// into camera-relative float3 buffers and builds one Embree BVH over all of
// them. Precision: vertices are transformed (model, then minus the eye) in
// double and rounded to float once, so a mesh far from the world origin (the
// far_offset workload at 1e6) keeps float precision relative to the camera.
#include <algorithm>
#include <cmath>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "truth/detail/tracer_impl.h"

namespace tessera::truth {
namespace {

std::string Where(const scene::Scene& scene) {
  return scene.source.empty() ? std::string("scene") : scene.source.string();
}

bool IsFinite(const glm::dmat4& m) {
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) {
      if (!std::isfinite(m[c][r])) return false;
    }
  }
  return true;
}

// The BVH is built over pre-transformed copies, which is exact only for
// affine placements (a projective model matrix would need a per-vertex divide
// that the rasterizer's clip-space interpolation does not share).
void ValidateInstance(const scene::Scene& scene, std::size_t i) {
  const scene::Instance& instance = scene.instances[i];
  const std::string name = "instance " + std::to_string(i);
  if (instance.mesh >= scene.meshes.size()) {
    Fail(Where(scene), name + " uses mesh " + std::to_string(instance.mesh) +
                           " but the scene has " + std::to_string(scene.meshes.size()) +
                           " meshes");
  }
  const glm::dmat4& m = instance.model;
  if (!IsFinite(m)) Fail(Where(scene), name + " has a non-finite model matrix");
  if (m[0][3] != 0.0 || m[1][3] != 0.0 || m[2][3] != 0.0 || m[3][3] != 1.0) {
    Fail(Where(scene), name + " has a model matrix that is not affine (bottom row must be 0 0 0 1)");
  }
}

void ValidateMesh(const scene::Scene& scene, std::size_t index) {
  const scene::Mesh& mesh = scene.meshes[index];
  const std::string name = "mesh " + std::to_string(index);
  const std::size_t n = mesh.x.size();
  if (mesh.y.size() != n || mesh.z.size() != n) {
    Fail(Where(scene), name + " has position arrays of different lengths");
  }
  if (mesh.indices.size() % 3 != 0) {
    Fail(Where(scene), name + " has " + std::to_string(mesh.indices.size()) +
                           " indices, not a multiple of 3");
  }
  const auto max_it = std::max_element(mesh.indices.begin(), mesh.indices.end());
  if (max_it != mesh.indices.end() && *max_it >= n) {
    const std::size_t at = static_cast<std::size_t>(max_it - mesh.indices.begin());
    Fail(Where(scene), name + ": face " + std::to_string(at / 3) + " uses vertex " +
                           std::to_string(*max_it) + " but the mesh has " + std::to_string(n) +
                           " vertices");
  }
}

void ValidateScene(const scene::Scene& scene) {
  scene::ValidateCamera(scene.camera, scene.width, scene.height, Where(scene));
  std::vector<bool> used(scene.meshes.size(), false);
  for (std::size_t i = 0; i < scene.instances.size(); ++i) {
    ValidateInstance(scene, i);
    used[scene.instances[i].mesh] = true;
  }
  for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
    if (used[m]) ValidateMesh(scene, m);
  }
}

// Interleaved float3 positions of one instance relative to the eye. Embree
// reads each vertex with a 16-byte SSE load, so the buffer carries 16 bytes
// of padding after the last vertex (Embree's documented requirement for
// vertex buffers). Embree cannot read SoA positions, hence this one copy.
std::vector<float> CameraRelativeVertices(const scene::Mesh& mesh, const glm::dmat4& model,
                                          const glm::dvec3& eye) {
  constexpr std::size_t kPaddingFloats = 16 / sizeof(float);
  const std::size_t n = mesh.num_vertices();
  std::vector<float> out(3 * n + kPaddingFloats, 0.0f);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 16384),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t v = r.begin(); v != r.end(); ++v) {
                        const glm::dvec4 world = model * glm::dvec4(mesh.x[v], mesh.y[v],
                                                                    mesh.z[v], 1.0);
                        const glm::dvec3 rel = glm::dvec3(world) - eye;
                        out[3 * v + 0] = static_cast<float>(rel.x);
                        out[3 * v + 1] = static_cast<float>(rel.y);
                        out[3 * v + 2] = static_cast<float>(rel.z);
                      }
                    });
  return out;
}

}  // namespace

Tracer::Impl::Impl(const scene::Scene& s, const RenderOptions& o)
    : scene(s),
      options(o),
      arena(ResolveThreads(o.threads)),
      // No "threads=N" in the config: with TBB tasking Embree would install a
      // process-wide tbb::global_control, throttling every other module. The
      // build runs inside `arena` instead, which bounds Embree's TBB tasks.
      device("") {
  ValidateScene(scene);
  frame = detail::MakeRayFrame(scene);
  rtc_scene = device.NewScene();
  // Robust mode makes Embree's triangle test watertight (no leaks through
  // shared edges); the context filter flag lets Trace choose per call whether
  // the backface filter runs, so one BVH serves culled and unculled truth.
  int flags = RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION;
  if (options.robust_truth) flags |= RTC_SCENE_FLAG_ROBUST;
  rtcSetSceneFlags(rtc_scene.get(), static_cast<RTCSceneFlags>(flags));
  rtcSetSceneBuildQuality(rtc_scene.get(), RTC_BUILD_QUALITY_HIGH);
  device.Check("configuring the scene");

  vertices.resize(scene.instances.size());
  arena.execute([&] {
    for (std::size_t i = 0; i < scene.instances.size(); ++i) {
      const scene::Instance& instance = scene.instances[i];
      const scene::Mesh& mesh = scene.meshes[instance.mesh];
      if (mesh.num_triangles() == 0 || mesh.num_vertices() == 0) continue;
      vertices[i] = CameraRelativeVertices(mesh, instance.model, scene.camera.eye);
      detail::GeometryHandle geometry = device.NewGeometry(RTC_GEOMETRY_TYPE_TRIANGLE);
      rtcSetSharedGeometryBuffer(geometry.get(), RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                 vertices[i].data(), 0, 3 * sizeof(float), mesh.num_vertices());
      // The mesh's own u32 index buffer, shared without a copy: the scene must
      // outlive the Tracer.
      rtcSetSharedGeometryBuffer(geometry.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                 mesh.indices.data(), 0, 3 * sizeof(std::uint32_t),
                                 mesh.num_triangles());
      rtcCommitGeometry(geometry.get());
      // geomID = instance index, so a hit's geomID is the mesh id written out.
      rtcAttachGeometryByID(rtc_scene.get(), geometry.get(), static_cast<unsigned>(i));
      device.Check("adding instance " + std::to_string(i));
    }
    rtcCommitScene(rtc_scene.get());
  });
  device.Check("building the BVH");
}

Tracer::Tracer(const scene::Scene& scene, const RenderOptions& options, Stats& stats) {
  ScopedTimer timer(stats, "truth.build");
  impl_ = std::make_unique<Impl>(scene, options);
}

Tracer::~Tracer() = default;

}  // namespace tessera::truth
