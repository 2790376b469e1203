// shade: every sample of a VisibilityBuffer gets a colour from its instance's
// material and the chosen model (detail/lighting.h); the box-filter resolve
// averages a pixel's samples, uncovered ones as transparent black, into
// premultiplied linear RGBA.
#include "shade/shade.h"

#include <string>
#include <vector>

#include "shade/detail/lighting.h"

namespace tessera::shade {
namespace {

constexpr std::string_view kWhere = "shade";

/// Flat intensities remembered per (mesh id, primitive id). Neighbouring
/// samples mostly see the same triangle, so a small direct-mapped table
/// spares recomputing its world-space normal; hits and misses give the same
/// value, so the result does not depend on the table.
class FaceCache {
 public:
  static constexpr int kBits = 12;
  FaceCache() : entries_(std::size_t{1} << kBits) {}
  /// The slot for `key`; `hit` tells whether it already holds key's value.
  double* Find(std::uint64_t key, bool& hit) {
    // Fibonacci hashing of the 64-bit key into kBits bits.
    Entry& e = entries_[(key * 0x9E3779B97F4A7C15ull) >> (64 - kBits)];
    hit = e.key == key;
    e.key = key;
    return &e.value;
  }

 private:
  struct Entry {
    std::uint64_t key = ~std::uint64_t{0};  // mesh id kNoHit is never shaded
    double value = 0.0;
  };
  std::vector<Entry> entries_;
};

std::string SampleName(const VisibilityBuffer& buffer, std::size_t index) {
  const std::size_t count = buffer.pattern.offsets.size();
  const std::size_t pixel = index / count;
  return "sample " + std::to_string(index % count) + " of pixel (" +
         std::to_string(pixel % buffer.width) + ", " + std::to_string(pixel / buffer.width) + ")";
}

void ValidateBuffer(const VisibilityBuffer& buffer) {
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
}

/// Colours one covered sample. Checks every id it follows, because a buffer
/// from a buggy producer must give an Error, not a crash.
class SampleShader {
 public:
  SampleShader(const VisibilityBuffer& buffer, const scene::Scene& scene, Shading shading)
      : buffer_(buffer), scene_(scene), shading_(shading) {
    if (shading_ == Shading::kFlat) light_ = detail::CameraLightDirection(scene.camera);
  }

  glm::dvec3 Color(std::size_t index) {
    const std::uint32_t mesh_id = buffer_.mesh_id[index];
    const std::uint32_t prim_id = buffer_.prim_id[index];
    if (mesh_id >= scene_.instances.size()) {
      Fail(kWhere, SampleName(buffer_, index) + " shows mesh " + std::to_string(mesh_id) +
                       " but the scene has " + std::to_string(scene_.instances.size()) +
                       " meshes");
    }
    const scene::Instance& instance = scene_.instances[mesh_id];
    const scene::Mesh& mesh = Geometry(instance, mesh_id, prim_id, index);
    const glm::dvec3 material(instance.material.color);
    switch (shading_) {
      case Shading::kNone: return detail::FalseColor(mesh_id);
      case Shading::kAmbient: return detail::kAmbientKa * detail::kAmbientIa * material;
      case Shading::kFlat: return material * FlatIntensity(instance, mesh, mesh_id, prim_id);
    }
    Fail(kWhere, "unknown shading model " + std::to_string(static_cast<int>(shading_)));
  }

 private:
  const scene::Mesh& Geometry(const scene::Instance& instance, std::uint32_t mesh_id,
                              std::uint32_t prim_id, std::size_t index) const {
    if (instance.mesh >= scene_.meshes.size()) {
      Fail(kWhere, "mesh " + std::to_string(mesh_id) + " places mesh data " +
                       std::to_string(instance.mesh) + " but the scene loaded " +
                       std::to_string(scene_.meshes.size()));
    }
    const scene::Mesh& mesh = scene_.meshes[instance.mesh];
    if (prim_id >= mesh.num_triangles()) {
      Fail(kWhere, SampleName(buffer_, index) + " shows triangle " + std::to_string(prim_id) +
                       " of mesh " + std::to_string(mesh_id) + ", which has " +
                       std::to_string(mesh.num_triangles()) + " triangles");
    }
    return mesh;
  }

  double FlatIntensity(const scene::Instance& instance, const scene::Mesh& mesh,
                       std::uint32_t mesh_id, std::uint32_t prim_id) {
    bool hit = false;
    double* cached = cache_.Find(std::uint64_t{mesh_id} << 32 | prim_id, hit);
    if (hit) return *cached;
    detail::WorldTriangle triangle;
    glm::dvec3* corners[3] = {&triangle.p0, &triangle.p1, &triangle.p2};
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.indices[std::size_t{prim_id} * 3 + k];
      if (v >= mesh.num_vertices() || v >= mesh.y.size() || v >= mesh.z.size()) {
        Fail(kWhere, "triangle " + std::to_string(prim_id) + " of mesh " +
                         std::to_string(mesh_id) + " uses vertex " + std::to_string(v) +
                         " but the mesh has " + std::to_string(mesh.num_vertices()));
      }
      const glm::dvec4 object(mesh.x[v], mesh.y[v], mesh.z[v], 1.0);
      *corners[k] = glm::dvec3(instance.model * object);
    }
    *cached = detail::FlatIntensity(triangle, scene_.camera.eye, light_);
    return *cached;
  }

  const VisibilityBuffer& buffer_;
  const scene::Scene& scene_;
  Shading shading_;
  glm::dvec3 light_{0.0};
  FaceCache cache_;
};

}  // namespace

std::optional<Shading> ParseShading(std::string_view text) {
  for (Shading s : {Shading::kNone, Shading::kAmbient, Shading::kFlat}) {
    if (text == ToString(s)) return s;
  }
  return std::nullopt;
}

std::string_view ToString(Shading shading) {
  switch (shading) {
    case Shading::kNone: return "none";
    case Shading::kAmbient: return "ambient";
    case Shading::kFlat: return "flat";
  }
  return "?";
}

Image Shade(const VisibilityBuffer& buffer, const scene::Scene& scene, Shading shading) {
  ValidateBuffer(buffer);
  SampleShader shader(buffer, scene, shading);
  const std::size_t count = buffer.pattern.offsets.size();
  Image image{buffer.width, buffer.height, {}};
  image.pixels.resize(static_cast<std::size_t>(buffer.width) * buffer.height);
  for (std::size_t pixel = 0; pixel < image.pixels.size(); ++pixel) {
    // Box filter in double: n equal float colours sum exactly (n < 2^29) and
    // divide back to the same float, so a fully covered pixel keeps its
    // sample colour bit for bit and k of n covered samples give alpha k/n.
    glm::dvec4 sum(0.0);
    for (std::size_t s = 0; s < count; ++s) {
      const std::size_t index = pixel * count + s;
      if (buffer.mesh_id[index] == kNoHit) continue;
      sum += glm::dvec4(shader.Color(index), 1.0);
    }
    image.pixels[pixel] = glm::vec4(sum / static_cast<double>(count));
  }
  return image;
}

}  // namespace tessera::shade
