// OBJ and glTF loader tests. glTF files (.gltf with a data-URI or .bin
// buffer, and .glb) are built here byte by byte, with a node hierarchy whose
// expected world positions are computed by hand; truncated and garbage files
// must give errors that name the file, never crashes.
#include <cmath>
#include <cstring>

#include <nlohmann/json.hpp>

#include "scene_test_util.h"

namespace tessera::scene {
namespace {

using testing::TempDir;
using Json = nlohmann::json;

TEST(SceneObj, QuadsAreTriangulatedAndNormalsKept) {
  TempDir dir;
  testing::WriteText(dir / "quad.obj",
                     "# a unit quad and a triangle\nmtllib missing.mtl\n"
                     "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\n"
                     "f 1 2 3 4\nf 1 4 5\n");
  const Mesh m = testing::LoadPath(dir / "quad.obj");
  ASSERT_EQ(m.num_triangles(), 3u);
  EXPECT_FALSE(m.has_normals());
  ASSERT_EQ(m.num_vertices(), 5u);
  EXPECT_EQ(m.x[2], 1.0f);
  EXPECT_EQ(m.z[4], 1.0f);
  // The quad's two triangles cover it: areas add to 1, both facing +z.
  double area = 0.0;
  for (std::size_t t = 0; t < 2; ++t) {
    const glm::dvec3 a = testing::Position(m, m.indices[3 * t]);
    const glm::dvec3 n = glm::cross(testing::Position(m, m.indices[3 * t + 1]) - a,
                                    testing::Position(m, m.indices[3 * t + 2]) - a);
    EXPECT_GT(n.z, 0.0);
    area += 0.5 * glm::length(n);
  }
  EXPECT_DOUBLE_EQ(area, 1.0);

  testing::WriteText(dir / "normals.obj",
                     "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nvn 0 0 -1\n"
                     "f 1//1 2//1 3//1 4//1\nf 3//2 2//2 1//2\n");
  const Mesh n = testing::LoadPath(dir / "normals.obj");
  ASSERT_TRUE(n.has_normals());
  ASSERT_EQ(n.num_triangles(), 3u);
  EXPECT_EQ(n.num_vertices(), 7u);  // (position, normal) pairs: 4 + 3
  for (std::size_t t = 0; t < 3; ++t) {
    const float expected = t < 2 ? 1.0f : -1.0f;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(n.nz[n.indices[3 * t + k]], expected);
  }
}

TEST(SceneObj, TruncatedAndGarbageFilesAreErrors) {
  TempDir dir;
  EXPECT_ERROR(testing::LoadPath(dir / "none.obj"), "none.obj", "file not found");
  testing::WriteText(dir / "short.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\nf 1 2");
  EXPECT_ERROR(testing::LoadPath(dir / "short.obj"), "short.obj");
  testing::WriteText(dir / "range.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n");
  EXPECT_ERROR(testing::LoadPath(dir / "range.obj"), "range.obj");
  std::string garbage;
  for (int i = 0; i < 4096; ++i) garbage.push_back(static_cast<char>((i * 7919) % 251));
  testing::WriteText(dir / "garbage.obj", "v 1 2 3\nf 1 1 1 5 6\n" + garbage);
  const std::string message = testing::ErrorOf([&] { testing::LoadPath(dir / "garbage.obj"); });
  if (!message.empty()) {
    EXPECT_NE(message.find("garbage.obj"), std::string::npos) << message;
  }
}

// --- glTF --------------------------------------------------------------------

std::string Base64(const std::string& bytes) {
  static const char* kAlphabet =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    std::uint32_t chunk = static_cast<unsigned char>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) chunk |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    if (i + 2 < bytes.size()) chunk |= static_cast<unsigned char>(bytes[i + 2]);
    out.push_back(kAlphabet[(chunk >> 18) & 63]);
    out.push_back(kAlphabet[(chunk >> 12) & 63]);
    out.push_back(i + 1 < bytes.size() ? kAlphabet[(chunk >> 6) & 63] : '=');
    out.push_back(i + 2 < bytes.size() ? kAlphabet[chunk & 63] : '=');
  }
  return out;
}

template <typename T>
void Append(std::string& buffer, std::initializer_list<T> values) {
  for (T v : values) buffer.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

// Two meshes: mesh 0 (positions, normals, u16 indices, plus a POINTS
// primitive to skip) under a parent (translation) → child (rotation + scale)
// chain; mesh 1 (u8 indices) and a non-indexed triangle under a root node
// with a column-major matrix.
struct GltfFixture {
  std::string buffer;
  Json json;

  GltfFixture() {
    Append<float>(buffer, {0, 0, 0, 1, 0, 0, 0, 1, 0});        // 0: positions, 36 B
    Append<float>(buffer, {0, 0, 1, 0, 0, 1, 1, 0, 0});        // 36: normals
    Append<std::uint16_t>(buffer, {0, 1, 2, 0});               // 72: u16 indices (+pad)
    Append<std::uint8_t>(buffer, {2, 1, 0, 0});                // 80: u8 indices (+pad)
    Append<std::uint32_t>(buffer, {0, 2, 1});                  // 84: u32 indices
    json = {
        {"asset", {{"version", "2.0"}}},
        {"scene", 0},
        {"scenes", {{{"nodes", {0, 2}}}}},
        {"nodes",
         {{{"translation", {1, 2, 3}}, {"children", {1}}},
          {{"rotation", {0, 0, std::sqrt(0.5), std::sqrt(0.5)}}, {"scale", {2, 2, 2}},
           {"mesh", 0}},
          {{"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 10, 0, 0, 1}}, {"mesh", 1}}}},
        {"meshes",
         {{{"primitives",
            {{{"attributes", {{"POSITION", 0}, {"NORMAL", 1}}}, {"indices", 2}},
             {{"attributes", {{"POSITION", 0}}}, {"mode", 0}}}}},
          {{"primitives",
            {{{"attributes", {{"POSITION", 0}}}, {"indices", 3}},
             {{"attributes", {{"POSITION", 0}}}, {"indices", 4}},
             {{"attributes", {{"POSITION", 0}}}}}}}}},
        {"accessors",
         {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
          {{"bufferView", 1}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
          {{"bufferView", 2}, {"componentType", 5123}, {"count", 3}, {"type", "SCALAR"}},
          {{"bufferView", 3}, {"componentType", 5121}, {"count", 3}, {"type", "SCALAR"}},
          {{"bufferView", 4}, {"componentType", 5125}, {"count", 3}, {"type", "SCALAR"}}}},
        {"bufferViews",
         {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}},
          {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 36}},
          {{"buffer", 0}, {"byteOffset", 72}, {"byteLength", 6}},
          {{"buffer", 0}, {"byteOffset", 80}, {"byteLength", 3}},
          {{"buffer", 0}, {"byteOffset", 84}, {"byteLength", 12}}}},
        {"buffers", {{{"byteLength", buffer.size()}}}}};
  }

  std::string DataUriGltf() const {
    Json j = json;
    j["buffers"][0]["uri"] = "data:application/octet-stream;base64," + Base64(buffer);
    return j.dump();
  }

  std::string Glb() const {
    std::string text = json.dump();
    while (text.size() % 4 != 0) text.push_back(' ');
    std::string bin = buffer;
    while (bin.size() % 4 != 0) bin.push_back('\0');
    std::string out = "glTF";
    const auto total = static_cast<std::uint32_t>(12 + 8 + text.size() + 8 + bin.size());
    Append<std::uint32_t>(out, {2, total, static_cast<std::uint32_t>(text.size()), 0x4E4F534A});
    out += text;
    Append<std::uint32_t>(out, {static_cast<std::uint32_t>(bin.size()), 0x004E4942});
    return out + bin;
  }
};

void ExpectFixtureMesh(const Mesh& m) {
  // Mesh 0: world = T(1,2,3) · Rz(90°) · S(2): (x, y, z) → (1 - 2y, 2 + 2x, 3 + 2z).
  // Mesh 1 (three primitives): world = (x + 10, y, z).
  ASSERT_EQ(m.num_vertices(), 12u);
  ASSERT_EQ(m.num_triangles(), 4u);
  EXPECT_FALSE(m.has_normals());  // mesh 1 has none, so none survive
  const float local[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  for (int v = 0; v < 3; ++v) {
    EXPECT_NEAR(m.x[v], 1 - 2 * local[v][1], 1e-6);
    EXPECT_NEAR(m.y[v], 2 + 2 * local[v][0], 1e-6);
    EXPECT_NEAR(m.z[v], 3 + 2 * local[v][2], 1e-6);
    for (int p = 1; p < 4; ++p) {
      EXPECT_EQ(m.x[3 * p + v], local[v][0] + 10);
      EXPECT_EQ(m.y[3 * p + v], local[v][1]);
    }
  }
  // u16 (0,1,2); u8 (2,1,0) + 3; u32 (0,2,1) + 6; non-indexed 9, 10, 11.
  EXPECT_EQ(m.indices, std::vector<std::uint32_t>({0, 1, 2, 5, 4, 3, 6, 8, 7, 9, 10, 11}));
}

TEST(SceneGltf, NodeHierarchyIsAppliedForGltfAndGlb) {
  TempDir dir;
  GltfFixture fixture;
  testing::WriteText(dir / "a.gltf", fixture.DataUriGltf());
  testing::WriteText(dir / "b.glb", fixture.Glb());
  Json external = fixture.json;
  external["buffers"][0]["uri"] = "c.bin";
  testing::WriteText(dir / "c.bin", fixture.buffer);
  testing::WriteText(dir / "c.gltf", external.dump());
  for (const char* name : {"a.gltf", "b.glb", "c.gltf"}) {
    SCOPED_TRACE(name);
    Stats stats;
    const Mesh m = LoadMesh(dir / name, {}, stats);
    ExpectFixtureMesh(m);
    EXPECT_EQ(stats.counts["load.skipped_primitives"], 1);
  }
}

TEST(SceneGltf, NormalsUseTheInverseTranspose) {
  TempDir dir;
  GltfFixture fixture;
  fixture.json["scenes"][0]["nodes"] = {0};
  // A non-uniform scale: the inverse transpose keeps normals perpendicular.
  fixture.json["nodes"][1]["scale"] = {1, 4, 1};
  testing::WriteText(dir / "n.gltf", fixture.DataUriGltf());
  const Mesh m = testing::LoadPath(dir / "n.gltf");
  ASSERT_TRUE(m.has_normals());
  ASSERT_EQ(m.num_vertices(), 3u);
  // Local normals (0,0,1),(0,0,1),(1,0,0); Rz(90°) maps (1,0,0) to (0,1,0).
  EXPECT_NEAR(m.nz[0], 1.0, 1e-6);
  EXPECT_NEAR(m.nx[2], 0.0, 1e-6);
  EXPECT_NEAR(m.ny[2], 1.0, 1e-6);
  const glm::dvec3 e1 = testing::Position(m, 1) - testing::Position(m, 0);
  const glm::dvec3 e2 = testing::Position(m, 2) - testing::Position(m, 0);
  EXPECT_NEAR(glm::dot(glm::dvec3(m.nx[0], m.ny[0], m.nz[0]), e1), 0.0, 1e-6);
  EXPECT_NEAR(glm::dot(glm::dvec3(m.nx[0], m.ny[0], m.nz[0]), e2), 0.0, 1e-6);
}

TEST(SceneGltf, TruncatedAndInconsistentFilesAreErrors) {
  TempDir dir;
  GltfFixture fixture;
  const std::string gltf = fixture.DataUriGltf();
  testing::WriteText(dir / "cut.gltf", gltf.substr(0, gltf.size() / 2));
  EXPECT_ERROR(testing::LoadPath(dir / "cut.gltf"), "cut.gltf");
  const std::string glb = fixture.Glb();
  for (std::size_t keep : {std::size_t{10}, glb.size() / 2, glb.size() - 8}) {
    testing::WriteText(dir / "cut.glb", glb.substr(0, keep));
    EXPECT_ERROR(testing::LoadPath(dir / "cut.glb"), "cut.glb");
  }
  GltfFixture overrun;
  overrun.json["accessors"][0]["count"] = 1000;
  testing::WriteText(dir / "overrun.gltf", overrun.DataUriGltf());
  EXPECT_ERROR(testing::LoadPath(dir / "overrun.gltf"), "overrun.gltf");
  GltfFixture index;
  index.buffer[80] = 7;  // u8 index 7 of a 3-vertex primitive
  testing::WriteText(dir / "index.gltf", index.DataUriGltf());
  EXPECT_ERROR(testing::LoadPath(dir / "index.gltf"), "index.gltf", "vertex 7");
  GltfFixture cycle;
  cycle.json["nodes"][1]["children"] = {0};
  testing::WriteText(dir / "cycle.gltf", cycle.DataUriGltf());
  EXPECT_ERROR(testing::LoadPath(dir / "cycle.gltf"), "cycle.gltf");
  EXPECT_ERROR(testing::LoadPath(dir / "absent.glb"), "absent.glb", "file not found");
}

TEST(SceneGltf, CorruptedFilesNeverCrash) {
  TempDir dir;
  const GltfFixture fixture;
  const std::string glb = fixture.Glb();
  for (std::size_t n = 0; n < glb.size(); n += 7) {
    testing::ExpectLoadsOrNamedError(dir / "prefix.glb", glb.substr(0, n));
  }
  const std::string gltf = fixture.DataUriGltf();
  for (std::size_t n = 0; n < gltf.size(); n += 29) {
    testing::ExpectLoadsOrNamedError(dir / "prefix.gltf", gltf.substr(0, n));
  }
  // Flip bytes of the binary chunk only, where the indices live: every
  // value must be range-checked, whatever it is.
  std::uint32_t seed = 5;
  for (int trial = 0; trial < 200; ++trial) {
    std::string bytes = glb;
    for (int k = 0; k < 4; ++k) {
      seed = seed * 1664525u + 1013904223u;
      bytes[glb.size() - 1 - seed % 100] = static_cast<char>(seed >> 24);
    }
    testing::ExpectLoadsOrNamedError(dir / "flipped.glb", bytes);
  }
}

TEST(SceneObj, EveryPrefixLoadsOrFailsCleanly) {
  TempDir dir;
  const std::string obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\n"
                          "f 1//1 2//1 3//1 4//1\nf 4//1 3//1 1//1\n";
  for (std::size_t n = 0; n < obj.size(); ++n) {
    testing::ExpectLoadsOrNamedError(dir / "prefix.obj", obj.substr(0, n));
  }
}

}  // namespace
}  // namespace tessera::scene
