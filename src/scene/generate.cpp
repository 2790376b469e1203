// Procedural meshes behind the scene file's "generate" object and the
// canonical workloads: cube, plane, UV sphere, triangle soup, terrain
// heightfield, slivers, thin interpenetrating sticks and degenerate
// triangles. All are deterministic: the
// random kinds draw from SplitMix64 seeded by the spec, the others from none.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "scene/detail/generate.h"
#include "scene/detail/loaders.h"

namespace tessera::scene {
namespace detail {
namespace {

struct KindInfo {
  const char* name;
  std::int64_t default_triangles;
  bool random;               ///< draws from the seed
  double vertices_per_tri;   ///< for the memory estimate
};
constexpr KindInfo kKinds[] = {{"cube", 12, false, 1.0},
                               {"plane", 2, false, 2.0},
                               {"sphere", 100000, false, 0.5},
                               {"soup", 1000000, true, 3.0},
                               {"terrain", 2 * 1024 * 1024, false, 0.5},
                               {"slivers", 10000, true, 3.0},
                               {"degenerate", 1000, true, 3.0},
                               {"sticks", 1200, true, 0.67}};

const KindInfo* FindKind(const std::string& name) {
  for (const KindInfo& k : kKinds) {
    if (name == k.name) return &k;
  }
  return nullptr;
}

void Reserve(Mesh& m, std::size_t vertices, std::size_t triangles, bool normals) {
  for (auto* a : {&m.x, &m.y, &m.z}) a->reserve(vertices);
  if (normals) {
    for (auto* a : {&m.nx, &m.ny, &m.nz}) a->reserve(vertices);
  }
  m.indices.reserve(3 * triangles);
}

void Push(Mesh& m, double x, double y, double z) {
  m.x.push_back(static_cast<float>(x));
  m.y.push_back(static_cast<float>(y));
  m.z.push_back(static_cast<float>(z));
}

void PushNormal(Mesh& m, double x, double y, double z) {
  m.nx.push_back(static_cast<float>(x));
  m.ny.push_back(static_cast<float>(y));
  m.nz.push_back(static_cast<float>(z));
}

void Tri(Mesh& m, std::uint32_t a, std::uint32_t b, std::uint32_t c) {
  m.indices.insert(m.indices.end(), {a, b, c});
}

Mesh Cube() {
  Mesh m;
  // Vertex i has x = bit 0, y = bit 1, z = bit 2 (0 → -0.5, 1 → +0.5).
  for (int i = 0; i < 8; ++i) {
    const double x = (i & 1) ? 0.5 : -0.5, y = (i & 2) ? 0.5 : -0.5, z = (i & 4) ? 0.5 : -0.5;
    Push(m, x, y, z);
    const double s = 1.0 / std::sqrt(3.0);  // corner normals: the outward diagonal
    PushNormal(m, 2 * x * s, 2 * y * s, 2 * z * s);
  }
  // Each face's corners counter-clockwise seen from outside (right-handed).
  constexpr std::uint32_t kFaces[6][4] = {{1, 3, 7, 5}, {0, 4, 6, 2},   // +x, -x
                                          {2, 6, 7, 3}, {0, 1, 5, 4},   // +y, -y
                                          {4, 5, 7, 6}, {0, 2, 3, 1}};  // +z, -z
  for (const auto& f : kFaces) {
    Tri(m, f[0], f[1], f[2]);
    Tri(m, f[0], f[2], f[3]);
  }
  return m;
}

Mesh Plane() {
  Mesh m;
  constexpr double kCorners[4][2] = {{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}};
  for (const auto& c : kCorners) {
    Push(m, c[0], c[1], 0.0);
    PushNormal(m, 0.0, 0.0, 1.0);
  }
  Tri(m, 0, 1, 2);
  Tri(m, 0, 2, 3);
  return m;
}

// UV sphere: S stacks (latitude bands), L slices; 2 poles and S-1 rings of L
// vertices, the seam shared by indexing slices modulo L. Triangles:
// 2L (caps) + 2L(S-2) (bands) = 2L(S-1). Square-ish cells want L ≈ 2S, so
// T ≈ 4S²: S = round(√(T/4)), then L is fitted to T.
Mesh Sphere(std::int64_t triangles) {
  const auto stacks = static_cast<std::uint32_t>(
      std::max<double>(2.0, std::round(std::sqrt(static_cast<double>(triangles) / 4.0))));
  const auto slices = static_cast<std::uint32_t>(std::max<double>(
      3.0, std::round(static_cast<double>(triangles) / (2.0 * (stacks - 1)))));
  Mesh m;
  const std::uint32_t south = 1 + (stacks - 1) * slices;
  Reserve(m, south + 1, 2 * std::size_t{slices} * (stacks - 1), true);
  auto vertex = [&](double theta, double phi) {
    const double s = std::sin(theta);
    const double x = s * std::sin(phi), y = std::cos(theta), z = s * std::cos(phi);
    Push(m, x, y, z);
    PushNormal(m, x, y, z);
  };
  vertex(0.0, 0.0);
  for (std::uint32_t i = 1; i < stacks; ++i) {
    for (std::uint32_t j = 0; j < slices; ++j) {
      vertex(std::numbers::pi * i / stacks, 2.0 * std::numbers::pi * j / slices);
    }
  }
  m.x.push_back(0.0f);
  m.y.push_back(-1.0f);
  m.z.push_back(0.0f);
  PushNormal(m, 0.0, -1.0, 0.0);
  auto ring = [&](std::uint32_t i, std::uint32_t j) { return 1 + (i - 1) * slices + j % slices; };
  for (std::uint32_t j = 0; j < slices; ++j) Tri(m, 0, ring(1, j), ring(1, j + 1));
  for (std::uint32_t i = 1; i + 1 < stacks; ++i) {
    for (std::uint32_t j = 0; j < slices; ++j) {
      Tri(m, ring(i, j), ring(i + 1, j), ring(i, j + 1));
      Tri(m, ring(i, j + 1), ring(i + 1, j), ring(i + 1, j + 1));
    }
  }
  for (std::uint32_t j = 0; j < slices; ++j) {
    Tri(m, south, ring(stacks - 1, j + 1), ring(stacks - 1, j));
  }
  return m;
}

// A random unit vector (uniform on the sphere: z uniform, azimuth uniform).
glm::dvec3 RandomDirection(SplitMix64& rng) {
  const double z = rng.Uniform(-1.0, 1.0);
  const double phi = rng.Uniform(0.0, 2.0 * std::numbers::pi);
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  return {r * std::cos(phi), r * std::sin(phi), z};
}

// Equilateral triangles of edge 0.02, centres uniform in [-1,1]^3, random
// plane and in-plane rotation; corners CCW around the normal (u, v, n is a
// right-handed frame), per-vertex normal = face normal.
Mesh Soup(std::int64_t triangles, std::uint64_t seed) {
  constexpr double kEdge = 0.02;
  const double radius = kEdge / std::sqrt(3.0);  // circumradius
  SplitMix64 rng(seed);
  Mesh m;
  const auto n = static_cast<std::size_t>(triangles);
  Reserve(m, 3 * n, n, true);
  for (std::size_t t = 0; t < n; ++t) {
    const glm::dvec3 c(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    const glm::dvec3 normal = RandomDirection(rng);
    const glm::dvec3 helper = std::fabs(normal.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 u = glm::normalize(glm::cross(helper, normal));
    const glm::dvec3 v = glm::cross(normal, u);
    const double angle = rng.Uniform(0.0, 2.0 * std::numbers::pi);
    for (int k = 0; k < 3; ++k) {
      const double a = angle + 2.0 * std::numbers::pi * k / 3.0;
      const glm::dvec3 p = c + radius * (std::cos(a) * u + std::sin(a) * v);
      Push(m, p.x, p.y, p.z);
      PushNormal(m, normal.x, normal.y, normal.z);
    }
    const auto base = static_cast<std::uint32_t>(3 * t);
    Tri(m, base, base + 1, base + 2);
  }
  return m;
}

}  // namespace

double TerrainHeight(double x, double z) {
  return 0.1 * std::sin(7.0 * x) * std::cos(5.0 * z) + 0.05 * std::sin(23.0 * x + 11.0 * z);
}

std::uint32_t TerrainSide(std::int64_t triangles) {
  return static_cast<std::uint32_t>(
      std::max(2.0, std::round(std::sqrt(static_cast<double>(triangles) / 2.0)) + 1.0));
}

void TerrainVertex(std::uint32_t n, std::size_t v, float out[6]) {
  const double step = 2.0 / (n - 1);
  const double x = -1.0 + step * static_cast<double>(v % n);
  const double z = -1.0 + step * static_cast<double>(v / n);
  const double d = 0.05 * std::cos(23.0 * x + 11.0 * z);
  const double hx = 0.7 * std::cos(7.0 * x) * std::cos(5.0 * z) + 23.0 * d;
  const double hz = -0.5 * std::sin(7.0 * x) * std::sin(5.0 * z) + 11.0 * d;
  const double len = std::sqrt(hx * hx + 1.0 + hz * hz);
  const double p[6] = {x, TerrainHeight(x, z), z, -hx / len, 1.0 / len, -hz / len};
  for (int k = 0; k < 6; ++k) out[k] = static_cast<float>(p[k]);
}

void TerrainCell(std::uint32_t n, std::size_t cell, std::uint32_t out[6]) {
  // (v00, v01, v10) and (v10, v01, v11) are counter-clockwise seen from +y.
  const auto i = static_cast<std::uint32_t>(cell % (n - 1));
  const auto j = static_cast<std::uint32_t>(cell / (n - 1));
  const std::uint32_t v00 = j * n + i, v10 = v00 + 1, v01 = v00 + n, v11 = v01 + 1;
  const std::uint32_t tris[6] = {v00, v01, v10, v10, v01, v11};
  std::copy(tris, tris + 6, out);
}

namespace {

// N×N grid over x,z ∈ [-1,1]; 2(N-1)² triangles, so N = round(√(T/2)) + 1
// (1025 for 2·1024²). Vertex (i, j) = index j·N + i; analytic normals. The
// streaming PLY writer draws the same vertices and cells one range at a time.
Mesh Terrain(std::int64_t triangles) {
  const std::uint32_t n = TerrainSide(triangles);
  Mesh m;
  const std::size_t cells = static_cast<std::size_t>(n - 1) * (n - 1);
  const std::size_t vertices = std::size_t{n} * n;
  // Appended into reserved storage: resize would first zero every array
  // (48 B per cell, 200 MB at terrain_8m) only for the loops to overwrite it.
  Reserve(m, vertices, 2 * cells, true);
  for (std::size_t v = 0; v < vertices; ++v) {
    float out[6];
    TerrainVertex(n, v, out);
    m.x.push_back(out[0]), m.y.push_back(out[1]), m.z.push_back(out[2]);
    m.nx.push_back(out[3]), m.ny.push_back(out[4]), m.nz.push_back(out[5]);
  }
  for (std::size_t c = 0; c < cells; ++c) {
    std::uint32_t tris[6];
    TerrainCell(n, c, tris);
    m.indices.insert(m.indices.end(), tris, tris + 6);
  }
  return m;
}

// Slivers: length 1, height 1e-6 (aspect 1e6), long axis in a random
// direction of the xy plane, centres in [-0.5,0.5]² × z ∈ [-0.5,0.5], facing
// +z. Coordinates stay below 1 in magnitude so float rounding (≤ 6e-8)
// changes the height by at most ~12%. Seen from 40 units (about 33 px per
// unit at 1080p, fov 45°) the area is 5e-7 · 33² ≈ 5e-4 px².
Mesh Slivers(std::int64_t triangles, std::uint64_t seed) {
  constexpr double kLength = 1.0, kHeight = 1e-6;
  SplitMix64 rng(seed);
  Mesh m;
  const auto n = static_cast<std::size_t>(triangles);
  Reserve(m, 3 * n, n, true);
  for (std::size_t t = 0; t < n; ++t) {
    const glm::dvec3 c(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5));
    const double a = rng.Uniform(0.0, 2.0 * std::numbers::pi);
    const glm::dvec3 d(std::cos(a), std::sin(a), 0.0), perp(-std::sin(a), std::cos(a), 0.0);
    const glm::dvec3 p[3] = {c - 0.5 * kLength * d, c + 0.5 * kLength * d, c + kHeight * perp};
    for (const glm::dvec3& q : p) {
      Push(m, q.x, q.y, q.z);
      PushNormal(m, 0.0, 0.0, 1.0);
    }
    const auto base = static_cast<std::uint32_t>(3 * t);
    Tri(m, base, base + 1, base + 2);
  }
  return m;
}

// One thin box from a to b (cross-section 2·half_w × 2·half_h, turned by
// `twist` about its axis): 8 vertices, 12 triangles, faces outward.
void ThinBox(Mesh& m, const glm::dvec3& a, const glm::dvec3& b, double half_w, double half_h,
             double twist) {
  const glm::dvec3 axis = glm::normalize(b - a);
  const glm::dvec3 up = std::abs(axis.y) < 0.9 ? glm::dvec3(0, 1, 0) : glm::dvec3(1, 0, 0);
  // (s0, u0, axis) right-handed, so that the faces below wind outward.
  const glm::dvec3 s0 = glm::normalize(glm::cross(axis, up)), u0 = glm::cross(axis, s0);
  const glm::dvec3 s = std::cos(twist) * s0 + std::sin(twist) * u0;
  const glm::dvec3 u = -std::sin(twist) * s0 + std::cos(twist) * u0;
  const auto base = static_cast<std::uint32_t>(m.num_vertices());
  constexpr int kCorner[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  for (const glm::dvec3& end : {a, b}) {
    for (const auto& c : kCorner) {
      const glm::dvec3 p = end + (c[0] * half_w) * s + (c[1] * half_h) * u;
      Push(m, p.x, p.y, p.z);
    }
  }
  const auto quad = [&](int i, int j, int k, int l) {
    Tri(m, base + i, base + j, base + k);
    Tri(m, base + i, base + k, base + l);
  };
  quad(0, 3, 2, 1);  // the end at a
  quad(4, 5, 6, 7);  // the end at b
  for (int k = 0; k < 4; ++k) quad(k, (k + 1) % 4, 4 + (k + 1) % 4, 4 + k);
}

// Sticks: the traits of thin-legged models (a spider, a chair, a plant):
// groups of eight legs, each a chain of three thin boxes from the group's
// centre, every box running 4% past its joints so that neighbours
// interpenetrate at a small bend (their faces near-parallel there), the
// legs crossing each other at the centre. A group is about 1 unit across,
// a box 0.01-0.03 thick; the groups stand on a square grid 1.2 apart.
Mesh Sticks(std::int64_t triangles, std::uint64_t seed) {
  SplitMix64 rng(seed);
  Mesh m;
  const auto boxes = static_cast<std::size_t>(std::max<std::int64_t>(1, triangles / 12));
  Reserve(m, 8 * boxes, 12 * boxes, false);
  const std::size_t groups = (boxes + 23) / 24;
  const auto columns = static_cast<std::size_t>(std::ceil(std::sqrt(static_cast<double>(groups))));
  glm::dvec3 joint(0.0), direction(1.0, 0.0, 0.0);
  // Every draw is a statement of its own: the order in which a call's
  // arguments are evaluated is unspecified, and the mesh must not depend on it.
  const auto draw = [&](double lo, double hi) { return rng.Uniform(lo, hi); };
  for (std::size_t k = 0; k < boxes; ++k) {
    if (k % 3 == 0) {  // a new leg from near the centre, outward and up
      const double a = draw(0.0, 2.0 * std::numbers::pi);
      const double x = draw(-0.1, 0.1), y = draw(-0.05, 0.05), z = draw(-0.1, 0.1);
      const double rise = draw(0.2, 0.6);
      const std::size_t group = k / 24;
      const glm::dvec3 centre(1.2 * static_cast<double>(group % columns), 0.0,
                              1.2 * static_cast<double>(group / columns));
      joint = centre + glm::dvec3(x, y, z);
      direction = glm::normalize(glm::dvec3(std::cos(a), rise, std::sin(a)));
    } else {  // bend down by a small angle and sideways a little
      const double dx = draw(-0.15, 0.15), dy = -draw(0.3, 0.9), dz = draw(-0.15, 0.15);
      direction = glm::normalize(direction + glm::dvec3(dx, dy, dz));
    }
    const double length = draw(0.25, 0.4);
    const double half_w = draw(0.005, 0.015);
    const double half_h = half_w * draw(0.5, 1.5);
    const double twist = draw(0.0, std::numbers::pi);
    const glm::dvec3 next = joint + length * direction;
    const glm::dvec3 reach = 0.04 * (next - joint);
    ThinBox(m, joint - reach, next + reach, half_w, half_h, twist);
    joint = next;
  }
  return m;
}

// Zero-area triangles only, cycling through four cases: a repeated index
// (a,a,b), one index three times, three distinct collinear vertices and three
// distinct coincident vertices. Positions lie on a 1/256 grid and steps are
// small multiples of 1/256, so collinearity is exact in float.
Mesh Degenerate(std::int64_t triangles, std::uint64_t seed) {
  SplitMix64 rng(seed);
  Mesh m;
  const auto n = static_cast<std::size_t>(triangles);
  Reserve(m, 3 * n, n, false);
  auto grid = [&](double lo, double hi) { return std::round(rng.Uniform(lo, hi) * 256) / 256; };
  for (std::size_t t = 0; t < n; ++t) {
    const glm::dvec3 p(grid(-1, 1), grid(-1, 1), grid(-1, 1));
    const glm::dvec3 d(grid(-0.25, 0.25), grid(-0.25, 0.25), grid(-0.25, 0.25));
    const auto base = static_cast<std::uint32_t>(m.num_vertices());
    switch (t % 4) {
      case 0:
        Push(m, p.x, p.y, p.z);
        Push(m, p.x + d.x, p.y + d.y, p.z + d.z);
        Tri(m, base, base, base + 1);
        break;
      case 1:
        Push(m, p.x, p.y, p.z);
        Tri(m, base, base, base);
        break;
      case 2:
        for (int k = 0; k < 3; ++k) Push(m, p.x + k * d.x, p.y + k * d.y, p.z + k * d.z);
        Tri(m, base, base + 1, base + 2);
        break;
      default:
        for (int k = 0; k < 3; ++k) Push(m, p.x, p.y, p.z);
        Tri(m, base, base + 1, base + 2);
        break;
    }
  }
  return m;
}

}  // namespace

const std::vector<std::string>& GenerateKinds() {
  static const std::vector<std::string> kNames = [] {
    std::vector<std::string> names;
    for (const KindInfo& k : kKinds) names.emplace_back(k.name);
    return names;
  }();
  return kNames;
}

std::string GenerateKindList() {
  std::string list;
  for (const KindInfo& k : kKinds) list += (list.empty() ? "" : ", ") + std::string(k.name);
  return list;
}

GenerateSpec NormalizeSpec(const GenerateSpec& spec, const std::string& where) {
  const KindInfo* kind = FindKind(spec.kind);
  if (kind == nullptr) {
    Fail(where, "unknown generate kind '" + spec.kind + "' (expected " + GenerateKindList() + ")");
  }
  // 2^31 triangles: far beyond the largest workload (2^27) and still a
  // vertex count (≤ 3 per triangle) that fits 32-bit indices.
  constexpr std::int64_t kMaxTriangles = std::int64_t{1} << 31;
  if (spec.triangles < 0 || spec.triangles > kMaxTriangles) {
    Fail(where, "generate.triangles must be in 0..2147483648 (got " +
                    std::to_string(spec.triangles) + ")");
  }
  GenerateSpec out = spec;
  // Cube and plane have a fixed size: any count asks for the same mesh.
  const bool fixed = out.kind == "cube" || out.kind == "plane";
  if (out.triangles == 0 || fixed) out.triangles = kind->default_triangles;
  if (!kind->random) out.seed = 0;
  const auto t = static_cast<std::uint64_t>(out.triangles);
  const auto vertices = static_cast<std::uint64_t>(kind->vertices_per_tri * t) + 8;
  CheckMemory(where, 12 * t + 24 * vertices,
              "generate " + spec.kind + " with " + std::to_string(t) + " triangles");
  return out;
}

}  // namespace detail

Mesh Generate(const GenerateSpec& spec) {
  const GenerateSpec s = detail::NormalizeSpec(spec, "generate");
  if (s.kind == "cube") return detail::Cube();
  if (s.kind == "plane") return detail::Plane();
  if (s.kind == "sphere") return detail::Sphere(s.triangles);
  if (s.kind == "soup") return detail::Soup(s.triangles, s.seed);
  if (s.kind == "terrain") return detail::Terrain(s.triangles);
  if (s.kind == "slivers") return detail::Slivers(s.triangles, s.seed);
  if (s.kind == "sticks") return detail::Sticks(s.triangles, s.seed);
  return detail::Degenerate(s.triangles, s.seed);
}

}  // namespace tessera::scene
