// The colour of one surface point (instance, triangle, barycentrics) under a
// shading model, shared by Shade (a z-buffer sample) and ResolveFragments (an
// A-buffer fragment) so that both give the same surface the same colour bit
// for bit. Internal to shade/.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "shade/detail/lighting.h"
#include "shade/shade.h"

namespace tessera::shade::detail {

/// A triangle as the shading models need it, in world space: the colours
/// that do not depend on the sample (flat: colour[0]; Gouraud: one per
/// vertex), corners, unit vertex normals and face normal turned to the side
/// the eye sees. The colours come first, so that a flat lookup reads the
/// cache line of its key (TriangleCache) and no other.
struct ShadedTriangle {
  glm::dvec3 colour[3];
  glm::dvec3 p[3];
  glm::dvec3 n[3];
  glm::dvec3 face{0.0};
  scene::RayBarycentrics bary;  ///< for Gouraud and Phong only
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
  Reflectance reflectance;
};

/// Frame-wide shading state shared read-only by every thread.
struct ShadingFrame {
  const scene::Scene* scene = nullptr;
  glm::dmat4 view{1.0};  ///< the scene camera's view matrix
  scene::ViewRays rays;  ///< of the shaded buffer's size (set by Shade)
  Shading shading = Shading::kFlat;
  LightRig rig;
  std::vector<VertexNormals> computed;  // per scene mesh; empty when not needed
  std::vector<InstanceFrame> instances;
};

inline bool NeedsBarycentrics(Shading shading) {
  return shading == Shading::kGouraud || shading == Shading::kPhong;
}

/// Builds the frame: lights, computed normals (once per mesh that has none)
/// and per-instance matrices. Instances naming missing meshes are left
/// without a mesh; a point showing one is an Error when shaded. Throws Error
/// for malformed mesh normals.
ShadingFrame MakeShadingFrame(const scene::Scene& scene, const ShadeOptions& options);

/// Triangles remembered per (mesh id, primitive id). Neighbouring samples
/// mostly see the same triangle, so a small direct-mapped table spares
/// rebuilding it; hits and misses give the same value, so the image does not
/// depend on the table (nor on which thread owns it).
class TriangleCache {
 public:
  // 4096 entries of ~250 bytes (1 MB) per thread: a 32×32 tile of an
  // A-buffer frame shows up to ~1000 triangles (glass: ~7 layers), which
  // 1024 entries kept colliding on; measured 8–10% less resolve CPU on glass
  // and sphere_1m at 16 samples, 4% less Shade (docs/abuffer.md).
  static constexpr int kBits = 12;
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

/// Colours surface points. Checks every id it follows, because a buffer from
/// a buggy producer must give an Error, not a crash. A Point has mesh_id(),
/// prim_id(), stored b1(), b2() and, for samples, position() (its screen
/// position) and stored() (whether b1, b2 exist), read only by Gouraud and
/// Phong, and Name() (what an Error calls it: "sample 3 of pixel (4, 5)").
class SurfaceShader {
 public:
  explicit SurfaceShader(const ShadingFrame& frame) : frame_(frame) {}

  /// Throws the Error that Color would throw for the point's ids (mesh,
  /// its data, triangle), without shading it.
  template <typename Point>
  void CheckIds(const Point& point) const {
    const std::uint32_t mesh_id = point.mesh_id();
    const std::uint32_t prim_id = point.prim_id();
    if (mesh_id >= frame_.instances.size()) FailMesh(point.Name(), mesh_id);
    const InstanceFrame& instance = frame_.instances[mesh_id];
    if (instance.mesh == nullptr) FailMissingMesh(mesh_id);
    if (prim_id >= instance.mesh->num_triangles()) FailTriangle(point.Name(), mesh_id, prim_id);
  }

  template <typename Point>
  glm::dvec3 Color(const Point& point) {
    CheckIds(point);
    const std::uint32_t mesh_id = point.mesh_id();
    const std::uint32_t prim_id = point.prim_id();
    const Reflectance& m = frame_.instances[mesh_id].reflectance;
    switch (frame_.shading) {
      case Shading::kNone: return FalseColor(mesh_id);
      case Shading::kAmbient: return m.ka * kAmbientIa * m.color;
      case Shading::kFlat: return Triangle(mesh_id, prim_id).colour[0];
      case Shading::kGouraud: {
        const ShadedTriangle& t = Triangle(mesh_id, prim_id);
        const glm::dvec3 b = Barycentrics(point, t);
        // Gouraud 1971: the vertex intensities, interpolated.
        return b[0] * t.colour[0] + b[1] * t.colour[1] + b[2] * t.colour[2];
      }
      case Shading::kPhong: {
        const ShadedTriangle& t = Triangle(mesh_id, prim_id);
        const glm::dvec3 b = Barycentrics(point, t);
        // Phong 1975: the normal interpolated and renormalised, the model
        // evaluated at the sample's world position.
        const glm::dvec3 p = b[0] * t.p[0] + b[1] * t.p[1] + b[2] * t.p[2];
        glm::dvec3 n = Unit(b[0] * t.n[0] + b[1] * t.n[1] + b[2] * t.n[2]);
        if (n == glm::dvec3(0.0)) n = t.face;
        return Illuminate(frame_.rig, m, p, n);
      }
    }
    FailShading();
  }

  /// (b0, b1, b2) of the point on its triangle `t`: the point's stored ones
  /// where its producer stored them, else (a point with a screen position)
  /// the scene's one definition along its view ray (scene::RayBarycentrics).
  template <typename Point>
  glm::dvec3 Barycentrics(const Point& point, const ShadedTriangle& t) const {
    if constexpr (requires { point.position(); }) {
      if (!point.stored()) {
        return t.bary.At(frame_.rays.At(point.position()));
      }
    }
    return StoredBarycentrics(point);
  }

  /// (b0, b1, b2) from a point's stored perspective-correct b1, b2 of the
  /// original triangle, b0 = 1 − b1 − b2. Throws Error when they are not
  /// finite.
  template <typename Point>
  static glm::dvec3 StoredBarycentrics(const Point& point) {
    const double b1 = point.b1(), b2 = point.b2();
    if (!std::isfinite(b1) || !std::isfinite(b2)) FailBarycentrics(point.Name());
    return {1.0 - b1 - b2, b1, b2};
  }

 private:
  [[noreturn]] void FailMesh(const std::string& name, std::uint32_t mesh_id) const;
  [[noreturn]] void FailMissingMesh(std::uint32_t mesh_id) const;
  [[noreturn]] void FailTriangle(const std::string& name, std::uint32_t mesh_id,
                                 std::uint32_t prim_id) const;
  [[noreturn]] static void FailBarycentrics(const std::string& name);
  [[noreturn]] void FailShading() const;

  const ShadedTriangle& Triangle(std::uint32_t mesh_id, std::uint32_t prim_id) {
    bool hit = false;
    ShadedTriangle* t = cache_.Find(std::uint64_t{mesh_id} << 32 | prim_id, hit);
    if (!hit) Build(mesh_id, prim_id, *t);
    return *t;
  }

  void Build(std::uint32_t mesh_id, std::uint32_t prim_id, ShadedTriangle& t) const;

  const ShadingFrame& frame_;
  TriangleCache cache_;
};

}  // namespace tessera::shade::detail
