// shade: every covered sample of a VisibilityBuffer gets a colour from its
// instance's material, the scene's lights and the chosen model
// (detail/lighting.h), once per sample (deferred), in parallel over tiles;
// the box-filter resolve averages a pixel's samples, uncovered ones as
// transparent black, into premultiplied linear RGBA.
#include "shade/shade.h"

#include <cmath>
#include <string>
#include <vector>

#include <tbb/blocked_range2d.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "shade/detail/lighting.h"

namespace tessera::shade {
namespace {

constexpr std::string_view kWhere = "shade";
/// Tiles of the shading pass: 32×32 pixels keep a tile's triangles hot in
/// the per-thread cache below and give ~2000 tasks at 1080p.
constexpr int kTilePx = 32;

/// A triangle as the shading models need it, in world space: corners, unit
/// vertex normals and face normal turned to the side the eye sees, and the
/// colours that do not depend on the sample (flat: colour[0]; Gouraud: one
/// per vertex).
struct ShadedTriangle {
  glm::dvec3 p[3];
  glm::dvec3 n[3];
  glm::dvec3 face{0.0};
  glm::dvec3 colour[3];
};

/// Per-instance state fixed for the frame: its mesh, the vertex normals to
/// use (the mesh's or computed ones) and the normal matrix (inverse
/// transpose of the model's linear part).
struct InstanceFrame {
  const scene::Mesh* mesh = nullptr;
  const float* nx = nullptr;
  const float* ny = nullptr;
  const float* nz = nullptr;
  glm::dmat3 normal_matrix{1.0};
  detail::Reflectance reflectance;
};

/// Frame-wide state shared read-only by every tile.
struct Frame {
  const VisibilityBuffer* buffer = nullptr;
  const scene::Scene* scene = nullptr;
  Shading shading = Shading::kFlat;
  detail::LightRig rig;
  std::vector<VertexNormals> computed;  // per scene mesh; empty when not needed
  std::vector<InstanceFrame> instances;
};

std::string SampleName(const VisibilityBuffer& buffer, std::size_t index) {
  const std::size_t count = buffer.pattern.offsets.size();
  const std::size_t pixel = index / count;
  return "sample " + std::to_string(index % count) + " of pixel (" +
         std::to_string(pixel % buffer.width) + ", " + std::to_string(pixel / buffer.width) + ")";
}

void ValidateBuffer(const VisibilityBuffer& buffer, bool needs_barycentrics) {
  if (buffer.width < 0 || buffer.height < 0 || buffer.pattern.offsets.empty()) {
    Fail(kWhere, "visibility buffer of " + std::to_string(buffer.width) + "x" +
                     std::to_string(buffer.height) + " pixels with " +
                     std::to_string(buffer.pattern.count()) + " samples cannot be shaded");
  }
  const std::size_t n = static_cast<std::size_t>(buffer.width) * buffer.height *
                        buffer.pattern.offsets.size();
  if (buffer.mesh_id.size() != n || buffer.prim_id.size() != n) {
    Fail(kWhere, "visibility buffer holds " + std::to_string(buffer.mesh_id.size()) +
                     " mesh ids and " + std::to_string(buffer.prim_id.size()) +
                     " primitive ids for " + std::to_string(n) + " samples");
  }
  if (needs_barycentrics && (buffer.b1.size() != n || buffer.b2.size() != n)) {
    Fail(kWhere, "visibility buffer holds " + std::to_string(buffer.b1.size()) + " b1 and " +
                     std::to_string(buffer.b2.size()) + " b2 barycentrics for " +
                     std::to_string(n) + " samples");
  }
}

bool NeedsVertexNormals(Shading shading) {
  return shading == Shading::kGouraud || shading == Shading::kPhong;
}

/// Builds the frame: lights, computed normals (once per mesh that has none)
/// and per-instance matrices. Instances naming missing meshes are left
/// without a mesh; a sample showing one is an Error when shaded.
Frame MakeFrame(const VisibilityBuffer& buffer, const scene::Scene& scene,
                const ShadeOptions& options) {
  Frame frame;
  frame.buffer = &buffer;
  frame.scene = &scene;
  frame.shading = options.shading;
  const bool lit = options.shading != Shading::kNone && options.shading != Shading::kAmbient;
  if (lit) frame.rig = detail::MakeLightRig(scene);
  frame.computed.resize(scene.meshes.size());
  for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
    const scene::Mesh& mesh = scene.meshes[m];
    if (!NeedsVertexNormals(options.shading)) continue;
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
    f.reflectance = detail::ToReflectance(instance.material);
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

/// Triangles remembered per (mesh id, primitive id). Neighbouring samples
/// mostly see the same triangle, so a small direct-mapped table spares
/// rebuilding it; hits and misses give the same value, so the image does not
/// depend on the table (nor on which thread owns it).
class TriangleCache {
 public:
  static constexpr int kBits = 10;  // 1024 entries of ~250 bytes per thread
  TriangleCache() : entries_(std::size_t{1} << kBits) {}
  /// The slot for `key`; `hit` tells whether it already holds key's value.
  ShadedTriangle* Find(std::uint64_t key, bool& hit) {
    // Fibonacci hashing of the 64-bit key into kBits bits.
    Entry& e = entries_[(key * 0x9E3779B97F4A7C15ull) >> (64 - kBits)];
    hit = e.key == key;
    e.key = key;
    return &e.value;
  }

 private:
  struct Entry {
    std::uint64_t key = ~std::uint64_t{0};  // mesh id kNoHit is never shaded
    ShadedTriangle value;
  };
  std::vector<Entry> entries_;
};

/// Colours one covered sample. Checks every id it follows, because a buffer
/// from a buggy producer must give an Error, not a crash.
class SampleShader {
 public:
  explicit SampleShader(const Frame& frame) : frame_(frame) {}

  glm::dvec3 Color(std::size_t index) {
    const VisibilityBuffer& buffer = *frame_.buffer;
    const std::uint32_t mesh_id = buffer.mesh_id[index];
    const std::uint32_t prim_id = buffer.prim_id[index];
    if (mesh_id >= frame_.instances.size()) {
      Fail(kWhere, SampleName(buffer, index) + " shows mesh " + std::to_string(mesh_id) +
                       " but the scene has " + std::to_string(frame_.instances.size()) +
                       " meshes");
    }
    const InstanceFrame& instance = frame_.instances[mesh_id];
    CheckTriangle(mesh_id, prim_id, index);
    const detail::Reflectance& m = instance.reflectance;
    switch (frame_.shading) {
      case Shading::kNone: return detail::FalseColor(mesh_id);
      case Shading::kAmbient: return m.ka * detail::kAmbientIa * m.color;
      case Shading::kFlat: return Triangle(mesh_id, prim_id).colour[0];
      case Shading::kGouraud: {
        const ShadedTriangle& t = Triangle(mesh_id, prim_id);
        const glm::dvec3 b = Barycentrics(index);
        // Gouraud 1971: the vertex intensities, interpolated.
        return b[0] * t.colour[0] + b[1] * t.colour[1] + b[2] * t.colour[2];
      }
      case Shading::kPhong: {
        const ShadedTriangle& t = Triangle(mesh_id, prim_id);
        const glm::dvec3 b = Barycentrics(index);
        // Phong 1975: the normal interpolated and renormalised, the model
        // evaluated at the sample's world position.
        const glm::dvec3 p = b[0] * t.p[0] + b[1] * t.p[1] + b[2] * t.p[2];
        glm::dvec3 n = detail::Unit(b[0] * t.n[0] + b[1] * t.n[1] + b[2] * t.n[2]);
        if (n == glm::dvec3(0.0)) n = t.face;
        return detail::Illuminate(frame_.rig, m, p, n);
      }
    }
    Fail(kWhere, "unknown shading model " + std::to_string(static_cast<int>(frame_.shading)));
  }

 private:
  void CheckTriangle(std::uint32_t mesh_id, std::uint32_t prim_id, std::size_t index) const {
    const InstanceFrame& instance = frame_.instances[mesh_id];
    if (instance.mesh == nullptr) {
      Fail(kWhere, "mesh " + std::to_string(mesh_id) + " places mesh data " +
                       std::to_string(frame_.scene->instances[mesh_id].mesh) +
                       " but the scene loaded " + std::to_string(frame_.scene->meshes.size()));
    }
    if (prim_id >= instance.mesh->num_triangles()) {
      Fail(kWhere, SampleName(*frame_.buffer, index) + " shows triangle " +
                       std::to_string(prim_id) + " of mesh " + std::to_string(mesh_id) +
                       ", which has " + std::to_string(instance.mesh->num_triangles()) +
                       " triangles");
    }
  }

  /// (b0, b1, b2) of the sample: the buffer's perspective-correct b1, b2 of
  /// the original triangle and b0 = 1 − b1 − b2.
  glm::dvec3 Barycentrics(std::size_t index) const {
    const double b1 = frame_.buffer->b1[index], b2 = frame_.buffer->b2[index];
    if (!std::isfinite(b1) || !std::isfinite(b2)) {
      Fail(kWhere, SampleName(*frame_.buffer, index) + " has non-finite barycentrics");
    }
    return {1.0 - b1 - b2, b1, b2};
  }

  const ShadedTriangle& Triangle(std::uint32_t mesh_id, std::uint32_t prim_id) {
    bool hit = false;
    ShadedTriangle* t = cache_.Find(std::uint64_t{mesh_id} << 32 | prim_id, hit);
    if (!hit) Build(mesh_id, prim_id, *t);
    return *t;
  }

  void Build(std::uint32_t mesh_id, std::uint32_t prim_id, ShadedTriangle& t) const {
    const InstanceFrame& f = frame_.instances[mesh_id];
    const scene::Mesh& mesh = *f.mesh;
    const glm::dmat4& model = frame_.scene->instances[mesh_id].model;
    std::uint32_t v[3];
    for (int k = 0; k < 3; ++k) {
      v[k] = mesh.indices[std::size_t{prim_id} * 3 + k];
      if (v[k] >= mesh.num_vertices() || v[k] >= mesh.y.size() || v[k] >= mesh.z.size()) {
        Fail(kWhere, "triangle " + std::to_string(prim_id) + " of mesh " +
                         std::to_string(mesh_id) + " uses vertex " + std::to_string(v[k]) +
                         " but the mesh has " + std::to_string(mesh.num_vertices()));
      }
      t.p[k] = glm::dvec3(model * glm::dvec4(mesh.x[v[k]], mesh.y[v[k]], mesh.z[v[k]], 1.0));
    }
    // Two-sided lighting: the side facing the eye is the one lit. The plane
    // test uses a corner, so it agrees with backface culling for the face.
    t.face = detail::Unit(glm::cross(t.p[1] - t.p[0], t.p[2] - t.p[0]));
    const double side = glm::dot(t.face, frame_.rig.eye - t.p[0]) < 0.0 ? -1.0 : 1.0;
    t.face *= side;
    const detail::Reflectance& m = f.reflectance;
    if (frame_.shading == Shading::kFlat) {
      // Bouknight 1970: one evaluation per face, at its centroid.
      const glm::dvec3 centroid = (t.p[0] + t.p[1] + t.p[2]) / 3.0;
      t.colour[0] = detail::Illuminate(frame_.rig, m, centroid, t.face);
      return;
    }
    for (int k = 0; k < 3; ++k) {
      const glm::dvec3 object(f.nx[v[k]], f.ny[v[k]], f.nz[v[k]]);
      t.n[k] = detail::Unit(f.normal_matrix * object) * side;
      if (t.n[k] == glm::dvec3(0.0)) t.n[k] = t.face;  // no usable vertex normal
    }
    if (frame_.shading != Shading::kGouraud) return;
    // Unit() of the stored unit normal is what Phong computes at a vertex
    // (1·n + 0·n' + 0·n''), so the two models agree there bit for bit.
    for (int k = 0; k < 3; ++k) {
      t.colour[k] = detail::Illuminate(frame_.rig, m, t.p[k], detail::Unit(t.n[k]));
    }
  }

  const Frame& frame_;
  TriangleCache cache_;
};

/// Shades and resolves the pixels of one tile.
void ShadeTile(const Frame& frame, SampleShader& shader, const tbb::blocked_range2d<int>& tile,
               Image& image) {
  const VisibilityBuffer& buffer = *frame.buffer;
  const std::size_t count = buffer.pattern.offsets.size();
  for (int y = tile.rows().begin(); y < tile.rows().end(); ++y) {
    for (int x = tile.cols().begin(); x < tile.cols().end(); ++x) {
      const std::size_t pixel = static_cast<std::size_t>(y) * buffer.width + x;
      // Box filter in double: n equal float colours sum exactly (n < 2^29)
      // and divide back to the same float, so a fully covered pixel keeps its
      // sample colour bit for bit and k of n covered samples give alpha k/n.
      glm::dvec4 sum(0.0);
      for (std::size_t s = 0; s < count; ++s) {
        const std::size_t index = pixel * count + s;
        if (buffer.mesh_id[index] == kNoHit) continue;
        sum += glm::dvec4(shader.Color(index), 1.0);
      }
      image.pixels[pixel] = glm::vec4(sum / static_cast<double>(count));
    }
  }
}

Image ShadeFrame(const Frame& frame, int threads) {
  const VisibilityBuffer& buffer = *frame.buffer;
  Image image{buffer.width, buffer.height, {}};
  image.pixels.resize(static_cast<std::size_t>(buffer.width) * buffer.height);
  if (image.pixels.empty()) return image;
  const tbb::blocked_range2d<int> all(0, buffer.height, kTilePx, 0, buffer.width, kTilePx);
  if (threads == 1) {
    SampleShader shader(frame);
    ShadeTile(frame, shader, all, image);
    return image;
  }
  tbb::enumerable_thread_specific<SampleShader> shaders(frame);
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(
        all,
        [&](const tbb::blocked_range2d<int>& tile) {
          ShadeTile(frame, shaders.local(), tile, image);
        },
        tbb::simple_partitioner());
  });
  return image;
}

}  // namespace

std::optional<Shading> ParseShading(std::string_view text) {
  for (Shading s : {Shading::kNone, Shading::kAmbient, Shading::kFlat, Shading::kGouraud,
                    Shading::kPhong}) {
    if (text == ToString(s)) return s;
  }
  return std::nullopt;
}

std::string_view ToString(Shading shading) {
  switch (shading) {
    case Shading::kNone: return "none";
    case Shading::kAmbient: return "ambient";
    case Shading::kFlat: return "flat";
    case Shading::kGouraud: return "gouraud";
    case Shading::kPhong: return "phong";
  }
  return "?";
}

Image Shade(const VisibilityBuffer& buffer, const scene::Scene& scene,
            const ShadeOptions& options) {
  if (options.threads < 0) Fail(kWhere, "threads must be 0 (all) or positive");
  ValidateBuffer(buffer, options.shading == Shading::kGouraud ||
                             options.shading == Shading::kPhong);
  const Frame frame = MakeFrame(buffer, scene, options);
  const int threads = ResolveThreads(options.threads);
  try {
    return ShadeFrame(frame, threads);
  } catch (const Error&) {
    // Tiles fail in any order; shading again on one thread reports the
    // first bad sample in buffer order, so the message is deterministic.
    if (threads == 1) throw;
    return ShadeFrame(frame, 1);
  }
}

Image Shade(const VisibilityBuffer& buffer, const scene::Scene& scene, Shading shading) {
  ShadeOptions options;
  options.shading = shading;
  return Shade(buffer, scene, options);
}

}  // namespace tessera::shade
