// Tracer construction: validates the scene, copies every instance's vertices
// into camera-relative float3 buffers and builds one Embree BVH over all of
// them. Precision: vertices are transformed (model, then minus the eye) in
// double and rounded to float once, so a mesh far from the world origin (the
// far_offset workload at 1e6) keeps float precision relative to the camera.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>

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
                           " but the scene has " + std::to_string(scene.meshes.size()) + " meshes");
  }
  const glm::dmat4& m = instance.model;
  if (!IsFinite(m)) Fail(Where(scene), name + " has a non-finite model matrix");
  if (m[0][3] != 0.0 || m[1][3] != 0.0 || m[2][3] != 0.0 || m[3][3] != 1.0) {
    Fail(Where(scene),
         name + " has a model matrix that is not affine (bottom row must be 0 0 0 1)");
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
    Fail(Where(scene),
         name + " has " + std::to_string(mesh.indices.size()) + " indices, not a multiple of 3");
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

// Camera-relative position of vertex v: model, then minus the eye, in
// double. The copy and the splitter both use this one function, so a split
// triangle's unsplit edges round to exactly the floats of the copy.
glm::dvec3 CameraRelative(const scene::Mesh& mesh, const glm::dmat4& model, const glm::dvec3& eye,
                          std::size_t v) {
  return glm::dvec3(model * glm::dvec4(mesh.x[v], mesh.y[v], mesh.z[v], 1.0)) - eye;
}

// Interleaved float3 positions of one instance relative to the eye, and each
// vertex's view-volume code. Embree reads each vertex with a 16-byte SSE
// load, so the buffer carries 16 bytes of padding after the last vertex
// (Embree's documented requirement for vertex buffers). Embree cannot read
// SoA positions, hence this one copy.
std::vector<float> CameraRelativeVertices(const scene::Mesh& mesh, const glm::dmat4& model,
                                          const glm::dvec3& eye, const detail::ViewVolume& volume,
                                          std::vector<std::uint16_t>& codes) {
  constexpr std::size_t kPaddingFloats = 16 / sizeof(float);
  const std::size_t n = mesh.num_vertices();
  std::vector<float> out(3 * n + kPaddingFloats, 0.0f);
  codes.assign(n, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 16384),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t v = r.begin(); v != r.end(); ++v) {
                        const glm::dvec3 rel = CameraRelative(mesh, model, eye, v);
                        out[3 * v + 0] = static_cast<float>(rel.x);
                        out[3 * v + 1] = static_cast<float>(rel.y);
                        out[3 * v + 2] = static_cast<float>(rel.z);
                        codes[v] = detail::VertexCode(volume, rel);
                      }
                    });
  return out;
}

glm::dvec3 StoredVertex(const std::vector<float>& xyz, std::uint32_t v) {
  return glm::dvec3(xyz[3 * std::size_t{v}], xyz[3 * std::size_t{v} + 1],
                    xyz[3 * std::size_t{v} + 2]);
}

// What one chunk of triangles contributes: its pieces and the triangles it
// split or flagged for the double re-check.
struct ChunkResult {
  detail::Pieces pieces;
  std::vector<std::uint32_t> split, recheck;
};

void Append(const ChunkResult& c, std::size_t num_triangles, detail::Pieces& out) {
  for (const std::uint32_t t : c.split) detail::SetBit(out.replaced, num_triangles, t);
  for (const std::uint32_t t : c.recheck) detail::SetBit(out.recheck, num_triangles, t);
  out.num_replaced += c.split.size();
  const auto offset = static_cast<std::uint32_t>(out.vertices.size() / 3);
  const detail::Pieces& p = c.pieces;
  out.vertices.insert(out.vertices.end(), p.vertices.begin(), p.vertices.end());
  for (const std::uint32_t v : p.indices) out.indices.push_back(v + offset);
  out.prim.insert(out.prim.end(), p.prim.begin(), p.prim.end());
  out.bary.insert(out.bary.end(), p.bary.begin(), p.bary.end());
  out.piece_ill.insert(out.piece_ill.end(), p.piece_ill.begin(), p.piece_ill.end());
}

// Splits the triangles that need it (split.h) and flags ill-conditioned ones
// (filter.h) in fixed chunks, joined in order: the result does not depend on
// the thread count.
detail::Pieces SplitInstance(const scene::Mesh& mesh, const glm::dmat4& model,
                             const glm::dvec3& eye, const detail::ViewVolume& volume,
                             const std::vector<float>& xyz,
                             const std::vector<std::uint16_t>& codes) {
  constexpr std::size_t kChunk = 1 << 16;
  const std::size_t num_triangles = mesh.num_triangles();
  std::vector<ChunkResult> chunks((num_triangles + kChunk - 1) / kChunk);
  tbb::parallel_for(std::size_t{0}, chunks.size(), [&](std::size_t c) {
    const std::size_t end = std::min(num_triangles, (c + 1) * kChunk);
    for (std::size_t t = c * kChunk; t < end; ++t) {
      const std::uint32_t* i = &mesh.indices[3 * t];
      const auto prim = static_cast<std::uint32_t>(t);
      if (detail::NeedsSplit(codes[i[0]], codes[i[1]], codes[i[2]])) {
        chunks[c].split.push_back(prim);
        detail::SplitTriangle(
            volume,
            {CameraRelative(mesh, model, eye, i[0]), CameraRelative(mesh, model, eye, i[1]),
             CameraRelative(mesh, model, eye, i[2])},
            prim, chunks[c].pieces);
      } else if (detail::IllConditioned(StoredVertex(xyz, i[0]), StoredVertex(xyz, i[1]),
                                        StoredVertex(xyz, i[2]))) {
        chunks[c].recheck.push_back(prim);
      }
    }
  });
  detail::Pieces out;
  for (const ChunkResult& c : chunks) Append(c, num_triangles, out);
  for (std::size_t k = 0; k < out.piece_ill.size(); ++k) {
    if (out.piece_ill[k] != 0) detail::SetBit(out.piece_recheck, out.piece_ill.size(), k);
  }
  if (!out.vertices.empty()) out.vertices.resize(out.vertices.size() + 4, 0.0f);  // padding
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
  // shared edges). Every trace runs a context filter (filter.h), whose
  // backface rule Trace switches per call: one BVH serves culled and
  // unculled truth.
  int flags = RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION;
  if (options.robust_truth) flags |= RTC_SCENE_FLAG_ROBUST;
  rtcSetSceneFlags(rtc_scene.get(), static_cast<RTCSceneFlags>(flags));
  rtcSetSceneBuildQuality(rtc_scene.get(), RTC_BUILD_QUALITY_HIGH);
  device.Check("configuring the scene");

  const detail::ViewVolume volume = detail::MakeViewVolume(frame, scene.camera);
  const std::size_t num_instances = scene.instances.size();
  vertices.resize(num_instances);
  pieces.resize(num_instances);
  views.resize(2 * num_instances);
  arena.execute([&] {
    for (std::size_t i = 0; i < num_instances; ++i) {
      const scene::Instance& instance = scene.instances[i];
      const scene::Mesh& mesh = scene.meshes[instance.mesh];
      if (mesh.num_triangles() == 0 || mesh.num_vertices() == 0) continue;
      std::vector<std::uint16_t> codes;
      vertices[i] = CameraRelativeVertices(mesh, instance.model, scene.camera.eye, volume, codes);
      pieces[i] = SplitInstance(mesh, instance.model, scene.camera.eye, volume, vertices[i], codes);
      AttachInstance(i);
    }
    rtcCommitScene(rtc_scene.get());
  });
  device.Check("building the BVH");
}

void Tracer::Impl::AttachTriangles(unsigned id, const float* xyz, std::size_t num_vertices,
                                   const std::uint32_t* indices, std::size_t num_triangles) {
  detail::GeometryHandle geometry = device.NewGeometry(RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetSharedGeometryBuffer(geometry.get(), RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, xyz, 0,
                             3 * sizeof(float), num_vertices);
  rtcSetSharedGeometryBuffer(geometry.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, indices, 0,
                             3 * sizeof(std::uint32_t), num_triangles);
  rtcCommitGeometry(geometry.get());
  rtcAttachGeometryByID(rtc_scene.get(), geometry.get(), id);
  device.Check("adding geometry " + std::to_string(id));
}

void Tracer::Impl::AttachInstance(std::size_t i) {
  const scene::Mesh& mesh = scene.meshes[scene.instances[i].mesh];
  const detail::Pieces& p = pieces[i];
  // geomID = instance index, so a hit's geomID is the mesh id written out.
  // The mesh's own u32 index buffer is shared without a copy (the scene
  // must outlive the Tracer); split triangles stay in it, and the filter
  // drops their hits in favour of their pieces.
  if (p.num_replaced < mesh.num_triangles()) {
    AttachTriangles(static_cast<unsigned>(i), vertices[i].data(), mesh.num_vertices(),
                    mesh.indices.data(), mesh.num_triangles());
    views[i] = {vertices[i].data(), mesh.indices.data(),
                p.replaced.empty() ? nullptr : p.replaced.data(),
                p.recheck.empty() ? nullptr : p.recheck.data()};
  }
  if (p.num_pieces() > 0) {
    AttachTriangles(PiecesGeometry(i), p.vertices.data(), p.vertices.size() / 3 - 1,
                    p.indices.data(), p.num_pieces());
    views[PiecesGeometry(i)] = {p.vertices.data(), p.indices.data(), nullptr,
                                p.piece_recheck.empty() ? nullptr : p.piece_recheck.data()};
  }
}

Tracer::Tracer(const scene::Scene& scene, const RenderOptions& options, Stats& stats) {
  ScopedTimer timer(stats, "truth.build");
  impl_ = std::make_unique<Impl>(scene, options);
}

Tracer::~Tracer() = default;

}  // namespace tessera::truth
