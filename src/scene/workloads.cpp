// The canonical workloads of WORKLOADS.md: their names, their geometry as
// parts (generated meshes placed by model matrices) and their baked meshes.
// Rotations use glm in double; random placements use SplitMix64 and are
// rounded to multiples of 1/1024 so they print exactly in the scene files.
// WriteWorkloadPly streams the terrains range by range (bounded memory).
#include <cmath>
#include <map>

#include <glm/gtc/matrix_transform.hpp>
#include <tbb/parallel_for.h>

#include "scene/detail/generate.h"
#include "scene/detail/loaders.h"
#include "scene/detail/ply.h"
#include "scene/detail/workloads.h"

namespace tessera::scene {
namespace detail {
namespace {

constexpr const char* kWorkloads[] = {
    "cube",          "sphere_100k", "sphere_1m",    "sphere_4m",       "soup_1m",
    "terrain_2m",    "terrain_8m",  "terrain_134m", "spheres_overlap", "glass",
    "glass_cross",   "bunny",       "near_far_1e9", "far_offset",      "slivers",
    "near_crossing", "guard_band",  "coplanar",     "degenerate"};

const char* kBunnyFile = "scenes/meshes/bunny.ply";

glm::dmat4 Translate(double x, double y, double z) {
  return glm::translate(glm::dmat4(1.0), glm::dvec3(x, y, z));
}
glm::dmat4 Scale(double s) { return glm::scale(glm::dmat4(1.0), glm::dvec3(s)); }
glm::dmat4 Rotate(double degrees, const glm::dvec3& axis) {
  return glm::rotate(glm::dmat4(1.0), glm::radians(degrees), axis);
}

WorkloadPart Part(const std::string& kind, std::int64_t triangles, const glm::dmat4& model,
                  glm::vec3 color = {0.8f, 0.8f, 0.8f}, float opacity = 1.0f) {
  WorkloadPart part;
  part.spec = GenerateSpec{kind, triangles, 1};
  part.model = model;
  part.material = Material{color, opacity};
  return part;
}

// terrain_134m carries no normals: 12 instead of 24 bytes per vertex keeps
// its PLY at 2.55 GB (67M vertices · 12 B + 134M faces · 13 B) instead of
// 3.36 GB and its mesh at 2.4 GB; shading derives averaged vertex normals.
bool OmitsNormals(const std::string& name) { return name == "terrain_134m"; }

void DropNormals(Mesh& mesh) {
  for (auto* a : {&mesh.nx, &mesh.ny, &mesh.nz}) std::vector<float>().swap(*a);
}

double Quantize(double v) { return std::round(v * 1024.0) / 1024.0; }

// 64 spheres (~20k triangles) on a 4×4×4 grid of spacing 0.4 in [-0.6,0.6]³,
// radius 0.22–0.27 (> half the spacing, so neighbours interpenetrate) and
// centres jittered by up to ±0.04; the cluster fits the canonical view.
std::vector<WorkloadPart> OverlappingSpheres() {
  std::vector<WorkloadPart> parts;
  SplitMix64 rng(1);
  for (int i = 0; i < 64; ++i) {
    const int gx = i % 4, gy = (i / 4) % 4, gz = i / 16;
    const double cx = Quantize(-0.6 + 0.4 * gx + rng.Uniform(-0.04, 0.04));
    const double cy = Quantize(-0.6 + 0.4 * gy + rng.Uniform(-0.04, 0.04));
    const double cz = Quantize(-0.6 + 0.4 * gz + rng.Uniform(-0.04, 0.04));
    const double r = Quantize(rng.Uniform(0.22, 0.27));
    const glm::vec3 color(0.25f + 0.25f * gx, 0.25f + 0.25f * gy, 0.25f + 0.25f * gz);
    parts.push_back(Part("sphere", 20000, Translate(cx, cy, cz) * Scale(r), color));
  }
  return parts;
}

std::vector<WorkloadPart> Extreme(const std::string& name, Camera& camera) {
  const glm::dvec3 kX(1, 0, 0), kY(0, 1, 0), kZ(0, 0, 1);
  const glm::vec3 kRed(0.9f, 0.3f, 0.2f), kBlue(0.2f, 0.5f, 0.9f), kGreen(0.3f, 0.8f, 0.3f);
  if (name == "near_far_1e9") {
    // Seen from 50 units, near 1e-4 and far 1e5 (ratio 1e9): the planes are
    // 1e-3 apart, the front one smaller and turned so both show.
    camera.eye = {0.0, 0.0, 50.0};
    camera.near = 1e-4;
    camera.far = 1e5;
    return {Part("plane", 0, Rotate(10, kZ) * Scale(30), kRed),
            Part("plane", 0, Translate(0, 0, -1e-3) * Scale(60), kBlue)};
  }
  if (name == "far_offset") {
    const glm::dvec3 offset(1e6, 0.0, 1e6);
    camera.eye += offset;
    camera.target += offset;
    return {Part("sphere", 100000, Translate(offset.x, offset.y, offset.z))};
  }
  if (name == "slivers") {
    // 13× the canonical eye: about 33 px per unit, so each sliver (area
    // 5e-7) covers ~5e-4 px² (generate.cpp derives it).
    camera.eye = {0.0, 7.8, 39.0};
    return {Part("slivers", 10000, glm::dmat4(1.0), kGreen)};
  }
  if (name == "near_crossing") {
    // A floor reaching 100 units behind the eye, and a wall through the
    // near plane 0.1 in front of the eye, nearly edge-on, receding right.
    return {Part("plane", 0, Translate(0, -0.5, 0) * Rotate(-90, kX) * Scale(200), kBlue),
            Part("plane", 0, Translate(0, 0.6, 2.9) * Rotate(70, kY) * Scale(20), kRed)};
  }
  if (name == "guard_band") {
    // At the canonical distance 1 unit ≈ 435 px, so a side of 4.6e4 units
    // spans ~2e7 px. One edge of the front quad runs through the image
    // centre; the back quad's diagonal crosses the left half.
    const double s = 4.6e4;
    return {Part("plane", 0, Rotate(30, kZ) * Translate(s / 2, 0, 0) * Scale(s), kRed),
            Part("plane", 0, Translate(0, 0, -0.5) * Rotate(-20, kZ) * Scale(2e5), kBlue)};
  }
  if (name == "coplanar") {
    return {Part("plane", 0, Scale(2), kRed), Part("plane", 0, Rotate(45, kZ) * Scale(1.5), kBlue),
            Part("cube", 0, Rotate(20, kY), kGreen), Part("cube", 0, Rotate(20, kY), kRed)};
  }
  if (name == "degenerate") {
    WorkloadPart file;
    file.file = "tests/data/scene/degenerate.ply";
    file.scene_only = true;
    return {Part("degenerate", 1000, glm::dmat4(1.0)), file};
  }
  return {};
}

}  // namespace

// Vertices are computed in parallel per chunk (each independent, so the
// bytes do not depend on the thread count); two triangles per cell in cell
// order, exactly as Generate lays them out.
PlyStream TerrainStream(std::int64_t triangles, bool normals) {
  const std::uint32_t n = TerrainSide(triangles);
  PlyStream stream;
  stream.num_vertices = std::uint64_t{n} * n;
  stream.num_triangles = 2 * std::uint64_t{n - 1} * (n - 1);
  stream.normals = normals;
  const int fields = normals ? 6 : 3;
  stream.vertices = [n, fields](std::uint64_t first, std::size_t count, float* out) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t i = r.begin(); i != r.end(); ++i) {
                          float v[6];
                          TerrainVertex(n, first + i, v);
                          std::copy(v, v + fields, out + i * fields);
                        }
                      });
  };
  stream.triangles = [n](std::uint64_t first, std::size_t count, std::uint32_t* out) {
    for (std::size_t i = 0; i < count; ++i) {
      const std::uint64_t t = first + i;
      std::uint32_t cell[6];
      TerrainCell(n, t / 2, cell);
      std::copy(cell + 3 * (t % 2), cell + 3 * (t % 2) + 3, out + 3 * i);
    }
  };
  return stream;
}

WorkloadScene DescribeWorkload(const std::string& name) {
  WorkloadScene scene;
  const glm::vec3 kWarm(0.9f, 0.6f, 0.3f), kGlass(0.5f, 0.7f, 0.9f);
  if (name == "demo") {
    scene.parts = {Part("sphere", 20000, Translate(-0.8, 0, 0) * Scale(0.6), {0.9f, 0.3f, 0.2f}),
                   Part("cube", 0,
                        Translate(0.8, 0, 0) * Rotate(30, {0, 1, 0}) * Rotate(15, {1, 0, 0}) *
                            Scale(0.8),
                        {0.2f, 0.5f, 0.9f})};
  } else if (name == "cube") {
    scene.parts = {Part("cube", 0, glm::dmat4(1.0))};
  } else if (name == "sphere_100k" || name == "sphere_1m" || name == "sphere_4m") {
    const std::int64_t t = name == "sphere_100k" ? 100000 : name == "sphere_1m" ? 1000000 : 4000000;
    scene.parts = {Part("sphere", t, glm::dmat4(1.0))};
  } else if (name == "soup_1m") {
    scene.parts = {Part("soup", 1000000, glm::dmat4(1.0))};
  } else if (name == "terrain_2m" || name == "terrain_8m" || name == "terrain_134m") {
    const std::int64_t side = name == "terrain_2m" ? 1024 : name == "terrain_8m" ? 2048 : 8192;
    scene.camera.eye = {0.0, 1.2, 2.2};
    scene.parts = {Part("terrain", 2 * side * side, glm::dmat4(1.0), {0.5f, 0.7f, 0.4f})};
  } else if (name == "spheres_overlap") {
    scene.parts = OverlappingSpheres();
  } else if (name == "glass") {
    scene.parts = {Part("sphere", 100000, glm::dmat4(1.0), kWarm)};
    for (double r : {1.2, 1.4, 1.6}) {
      scene.parts.push_back(Part("sphere", 100000, Scale(r), kGlass, 0.3f));
    }
  } else if (name == "glass_cross") {
    // Two transparent shells that interpenetrate: surfaces cross inside
    // pixels along their intersection curve (the A-buffer's per-sample order).
    scene.parts = {Part("sphere", 100000, Translate(-0.35, 0.0, 0.0) * Scale(0.8), kGlass, 0.5f),
                   Part("sphere", 100000, Translate(0.4, 0.0, 0.0) * Scale(0.7), kGlass, 0.6f)};
  } else if (name == "bunny") {
    // The scan spans about [-0.5, 0.5]; scaled by 1.6 it fills the canonical view.
    WorkloadPart part;
    part.file = kBunnyFile;
    part.model = Scale(1.6);
    scene.parts = {part};
  } else {
    scene.parts = Extreme(name, scene.camera);
  }
  if (scene.parts.empty()) {
    std::string known;
    for (const char* w : kWorkloads) known += (known.empty() ? "" : ", ") + std::string(w);
    Fail("workload '" + name + "'", "unknown (expected one of " + known + ")");
  }
  return scene;
}

}  // namespace detail

std::vector<std::string> WorkloadNames() {
  return std::vector<std::string>(std::begin(detail::kWorkloads), std::end(detail::kWorkloads));
}

Mesh GenerateWorkload(const std::string& name) {
  const detail::WorkloadScene scene = detail::DescribeWorkload(name);
  if (name == "demo") Fail("workload 'demo'", "unknown (demo is a scene file, not a workload)");
  std::vector<const detail::WorkloadPart*> parts;
  for (const detail::WorkloadPart& p : scene.parts) {
    if (!p.scene_only) parts.push_back(&p);
  }
  auto make = [&](const detail::WorkloadPart& p) {
    if (p.file.empty()) return Generate(p.spec);
    Stats ignored;
    if (!std::filesystem::exists(p.file)) {
      Fail(p.file, "missing: workload '" + name + "' reads it relative to the working directory; "
                       "run tools/fetch-bunny from the repository root to create it");
    }
    return LoadMesh(p.file, LoadOptions{}, ignored);
  };
  // A single untransformed part is returned as generated: no copy, which
  // matters for terrain_134m (2.4 GB).
  if (parts.size() == 1 && parts[0]->model == glm::dmat4(1.0)) {
    Mesh mesh = make(*parts[0]);
    if (detail::OmitsNormals(name)) detail::DropNormals(mesh);
    return mesh;
  }
  std::map<std::tuple<std::string, std::int64_t, std::uint64_t, std::string>, Mesh> cache;
  Mesh merged;
  for (const detail::WorkloadPart* p : parts) {
    const auto key = std::make_tuple(p->spec.kind, p->spec.triangles, p->spec.seed, p->file);
    auto it = cache.find(key);
    if (it == cache.end()) it = cache.emplace(key, make(*p)).first;
    detail::AppendTransformed(merged, it->second, p->model);
  }
  return merged;
}

void WriteWorkloadPly(const std::string& name, const std::filesystem::path& path,
                      Stats& stats) {
  ScopedTimer timer(stats, "gen");
  const detail::WorkloadScene scene = detail::DescribeWorkload(name);
  const detail::WorkloadPart& first = scene.parts.front();
  const bool terrain = scene.parts.size() == 1 && first.file.empty() &&
                       first.spec.kind == "terrain" && first.model == glm::dmat4(1.0);
  std::uint64_t vertices = 0, triangles = 0;
  if (terrain) {
    const detail::PlyStream stream =
        detail::TerrainStream(first.spec.triangles, !detail::OmitsNormals(name));
    detail::WritePlyStream(stream, path);
    vertices = stream.num_vertices;
    triangles = stream.num_triangles;
  } else {
    const Mesh mesh = GenerateWorkload(name);
    WritePly(mesh, path);
    vertices = mesh.num_vertices();
    triangles = mesh.num_triangles();
  }
  stats.Add("gen.vertices", static_cast<std::int64_t>(vertices));
  stats.Add("gen.triangles", static_cast<std::int64_t>(triangles));
  stats.Add("gen.bytes", static_cast<std::int64_t>(std::filesystem::file_size(path)));
}

}  // namespace tessera::scene
