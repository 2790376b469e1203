// scene: what is drawn. Meshes (SoA), the scene file, the camera and its
// projection per depth format, mesh loaders (PLY, OBJ, glTF), the PLY writer
// and the procedural generators behind the canonical workloads.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/core.h"

namespace tessera::scene {

/// A triangle mesh. Positions are SoA (one array per axis) so the vertex stage
/// can load a lane-wide run of each; indices are three u32 per triangle.
/// Normals are optional: either empty or one per vertex.
struct Mesh {
  std::vector<float> x, y, z;
  std::vector<std::uint32_t> indices;
  std::vector<float> nx, ny, nz;

  std::size_t num_vertices() const { return x.size(); }
  std::size_t num_triangles() const { return indices.size() / 3; }
  bool has_normals() const { return !nx.empty(); }
};

/// Surface appearance for the local illumination model of shade/ (Phong 1975,
/// as in the lecture): I = C·ka·Ia + Σ Il·(C·kd·max(0, N·L) + ks·max(0, R·V)^shininess).
/// The defaults (ka = kd = 1, ks = 0) keep the ambient image equal to the
/// colour and the flat image equal to C·(Ia + Il·max(0, N·L)) of the default light.
struct Material {
  glm::vec3 color{0.8f, 0.8f, 0.8f};
  float opacity = 1.0f;
  float ka = 1.0f;          ///< ambient reflection coefficient
  float kd = 1.0f;          ///< diffuse reflection coefficient
  float ks = 0.0f;          ///< specular reflection coefficient (white highlight)
  float shininess = 32.0f;  ///< Phong exponent n of (R·V)^n
};

/// A light source. Directional lights shine along `direction` (the way the
/// light travels, from the light into the scene); point lights sit at
/// `position` and are not attenuated with distance. Camera-space lights move
/// with the camera (view space: x right, y up, -z forward).
struct Light {
  enum class Kind { kDirectional, kPoint };
  enum class Space { kWorld, kCamera };
  Kind kind = Kind::kDirectional;
  Space space = Space::kWorld;
  glm::dvec3 direction{0.0, -1.0, 0.0};
  glm::dvec3 position{0.0, 0.0, 0.0};
  glm::dvec3 color{1.0, 1.0, 1.0};  ///< linear RGB, each >= 0
  double intensity = 1.0;           ///< >= 0, multiplies color
};

/// The light of a scene that names none: directional, fixed to the camera,
/// coming from above its left shoulder (travelling along view-space
/// (0.4, -0.6, -1)), intensity 0.85 so that with the default ambient 0.15 a
/// face turned fully towards it shows exactly its colour.
inline Light DefaultLight() {
  Light light;
  light.space = Light::Space::kCamera;
  light.direction = {0.4, -0.6, -1.0};
  light.intensity = 0.85;
  return light;
}

/// One entry of the scene's "meshes" array: a mesh placed by a model matrix.
/// Its index in Scene::instances is the mesh id written to the
/// VisibilityBuffer.
struct Instance {
  std::uint32_t mesh = 0;           ///< index into Scene::meshes
  glm::dmat4 model{1.0};            ///< world from object (column-major, GLM)
  Material material;
};

/// A pinhole camera. View space is right-handed and looks down -z.
struct Camera {
  glm::dvec3 eye{0.0, 0.6, 3.0};
  glm::dvec3 target{0.0, 0.0, 0.0};
  glm::dvec3 up{0.0, 1.0, 0.0};
  double fov_y_deg = 45.0;
  double near = 0.1;
  double far = 100.0;
};

struct Scene {
  Camera camera;
  int width = 1920;
  int height = 1080;
  std::vector<Mesh> meshes;
  std::vector<Instance> instances;
  std::filesystem::path source;     ///< the scene file, for messages
  std::vector<Light> lights{DefaultLight()};  ///< "lights"; [] leaves only ambient
  glm::dvec3 ambient{0.15, 0.15, 0.15};       ///< Ia of the lit models ("ambient")
  std::string shading;              ///< "shading" of the file; empty when not given
  // Rendering defaults of the file; command-line flags override them.
  std::optional<Method> method;        ///< "method"
  std::optional<Precision> precision;  ///< "precision": fast or exact
  std::optional<int> samples;          ///< "samples": 1, 2, 4, 8, 16, 32 or 64
  std::optional<int> abuffer_budget;   ///< "abuffer_budget": 1..1024 fragments per pixel
  std::optional<ABufferOrder> abuffer_order;  ///< "abuffer_order": exact or zmin
};

// --- camera ------------------------------------------------------------------

/// View matrix (view from world).
glm::dmat4 ViewMatrix(const Camera& camera);
/// Projection (clip from view) for a depth format. Clip w is -z_view; clip
/// x/w, y/w are in [-1,1] inside the frustum; clip z/w is the format's window
/// depth (see core's DepthFormat).
glm::dmat4 ProjectionMatrix(const Camera& camera, double aspect, DepthFormat format);
/// Screen position (pixels, y down, pixel (i,j) covers [i,i+1)×[j,j+1)) of
/// the clip-space point (x, y, w):  x_s = (x/w + 1)/2·W,  y_s = (1 - y/w)/2·H.
glm::dvec2 ClipToScreen(double x, double y, double w, int width, int height);
/// The view rays of a width × height image of `camera`: At(s) is the
/// direction, in view space (the eye at the origin, looking down -z),
/// through screen position `s` (pixels, y down), the point of view depth 1
/// that ProjectionMatrix maps to `s`. Built once per frame, evaluated per
/// sample.
class ViewRays {
 public:
  ViewRays() = default;
  ViewRays(const Camera& camera, int width, int height);
  glm::dvec3 At(glm::dvec2 s) const {
    const double ndc_x = 2.0 * s.x / width_ - 1.0;
    const double ndc_y = 1.0 - 2.0 * s.y / height_;
    return glm::dvec3(ndc_x * tan_x_, ndc_y * tan_y_, -1.0);
  }
  /// Half the view's width and height at view depth 1.
  double tan_x() const { return tan_x_; }
  double tan_y() const { return tan_y_; }

 private:
  double width_ = 1.0, height_ = 1.0;
  double tan_x_ = 0.0, tan_y_ = 0.0;
};

/// The one definition of a sample's barycentrics (every engine and contract):
/// perspective-correct, of the original triangle, where the sample's view
/// ray meets the triangle's plane, in double. With q_k the vertices in view
/// space, b_k = ray·(q_{k+1} × q_{k+2}) / Σ_j ray·(q_{j+1} × q_{j+2}): the
/// signed volumes of the ray with each edge, which no clip, snap or fan
/// piece changes. (1/3, 1/3, 1/3) when the ray runs in the triangle's plane
/// (a triangle seen exactly edge-on). Built once per triangle, evaluated per
/// sample.
class RayBarycentrics {
 public:
  RayBarycentrics() = default;
  explicit RayBarycentrics(const std::array<glm::dvec3, 3>& view_vertices);
  glm::dvec3 At(const glm::dvec3& view_ray) const;

 private:
  std::array<glm::dvec3, 3> edge_planes_{};  ///< q_{k+1} × q_{k+2}
};

/// Checks a camera against an image size and throws Error naming `where`.
void ValidateCamera(const Camera& camera, int width, int height, const std::string& where);

// --- loading -------------------------------------------------------------------

/// Options of scene/mesh loading.
struct LoadOptions {
  /// Drop triangles that use a NaN/Inf vertex (counted in stats
  /// "load.dropped_nonfinite") instead of failing.
  bool drop_nonfinite = false;
};

/// Parses a scene file (docs/scene-format.md). Mesh files are resolved
/// relative to the scene file. Throws Error naming the file and problem.
Scene LoadScene(const std::filesystem::path& path, const LoadOptions& options, Stats& stats);
/// Loads a mesh by extension: .ply, .obj, .gltf, .glb.
Mesh LoadMesh(const std::filesystem::path& path, const LoadOptions& options, Stats& stats);
/// Checks every index is in range and every position finite; with
/// drop_nonfinite, removes offending triangles instead. `where` names the file.
void ValidateMesh(Mesh& mesh, const std::string& where, const LoadOptions& options, Stats& stats);

/// Writes binary little-endian PLY (float x y z, optional nx ny nz,
/// uchar-count uint-index faces), atomically.
void WritePly(const Mesh& mesh, const std::filesystem::path& path);

// --- generators ----------------------------------------------------------------

/// A procedural mesh request, as in the scene file's "generate" object.
struct GenerateSpec {
  std::string kind;                ///< sphere | soup | terrain | cube
  std::int64_t triangles = 0;      ///< approximate; 0 → the kind's default
  std::uint64_t seed = 1;
};
Mesh Generate(const GenerateSpec& spec);

/// Names of the canonical workloads (WORKLOADS.md) that `tessera gen` writes.
std::vector<std::string> WorkloadNames();
/// The mesh of a canonical workload, deterministically. Throws Error for an
/// unknown name (listing the known ones).
Mesh GenerateWorkload(const std::string& name);
/// Writes workload `name` as WritePly would write GenerateWorkload(name), but
/// terrains stream range by range in bounded memory (terrain_134m: 2.5 GB of
/// file, never in memory). Checks free disk space first; atomic. Stats get
/// timings_ms.gen and counts gen.vertices, gen.triangles, gen.bytes.
void WriteWorkloadPly(const std::string& name, const std::filesystem::path& path, Stats& stats);

}  // namespace tessera::scene
