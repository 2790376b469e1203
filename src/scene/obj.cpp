// Wavefront OBJ through tinyobjloader (triangulate = true, so quads and
// larger polygons arrive as triangles). Positions, and normals when every
// corner has one. Every index is checked here: garbage must not crash.
#include <string_view>
#include <unordered_map>

#include <tiny_obj_loader.h>

#include "scene/detail/loaders.h"

namespace tessera::scene::detail {
namespace {

// tinyobjloader reports some fatal problems as warnings and skips the face;
// silently losing faces would hide broken files, so these become errors.
constexpr std::string_view kFatalWarnings[] = {"Degenerated face", "invalid vertex index",
                                               "out of bounds", "Failed parse"};

std::string FirstLine(const std::string& text) {
  std::string line = text.substr(0, text.find('\n'));
  while (!line.empty() && (line.back() == '.' || line.back() == '\r')) line.pop_back();
  return line;
}

// OBJ indexes positions and normals separately; a mesh vertex is a
// (position, normal) pair. Without normals positions map one to one.
Mesh SharedPositions(const tinyobj::ObjReader& reader, std::size_t corners) {
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  const std::size_t num_positions = attrib.vertices.size() / 3;
  Mesh mesh;
  mesh.indices.reserve(corners);
  mesh.x.resize(num_positions);
  mesh.y.resize(num_positions);
  mesh.z.resize(num_positions);
  for (std::size_t v = 0; v < num_positions; ++v) {
    mesh.x[v] = attrib.vertices[3 * v];
    mesh.y[v] = attrib.vertices[3 * v + 1];
    mesh.z[v] = attrib.vertices[3 * v + 2];
  }
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    for (const tinyobj::index_t& idx : shape.mesh.indices) {
      mesh.indices.push_back(static_cast<std::uint32_t>(idx.vertex_index));
    }
  }
  return mesh;
}

Mesh PairedVertices(const tinyobj::ObjReader& reader, std::size_t corners) {
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  Mesh mesh;
  mesh.indices.reserve(corners);
  std::unordered_map<std::uint64_t, std::uint32_t> vertex_of;
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    for (const tinyobj::index_t& idx : shape.mesh.indices) {
      const std::uint64_t key = (static_cast<std::uint64_t>(idx.vertex_index) << 32) |
                                static_cast<std::uint32_t>(idx.normal_index);
      auto [it, inserted] = vertex_of.try_emplace(key, static_cast<std::uint32_t>(mesh.x.size()));
      if (inserted) {
        const auto p = static_cast<std::size_t>(idx.vertex_index);
        const auto n = static_cast<std::size_t>(idx.normal_index);
        mesh.x.push_back(attrib.vertices[3 * p]);
        mesh.y.push_back(attrib.vertices[3 * p + 1]);
        mesh.z.push_back(attrib.vertices[3 * p + 2]);
        mesh.nx.push_back(attrib.normals[3 * n]);
        mesh.ny.push_back(attrib.normals[3 * n + 1]);
        mesh.nz.push_back(attrib.normals[3 * n + 2]);
      }
      mesh.indices.push_back(it->second);
    }
  }
  return mesh;
}

void CheckParse(const tinyobj::ObjReader& reader, bool ok, const std::string& where) {
  if (!ok || !reader.Error().empty()) {
    Fail(where, "OBJ parse error: " + FirstLine(reader.Error().empty() ? "unknown error"
                                                                        : reader.Error()));
  }
  for (std::string_view fatal : kFatalWarnings) {
    if (reader.Warning().find(fatal) != std::string::npos) {
      const std::size_t at = reader.Warning().find(fatal);
      const std::size_t line_start = reader.Warning().rfind('\n', at);
      Fail(where, FirstLine(reader.Warning().substr(line_start == std::string::npos
                                                        ? 0
                                                        : line_start + 1)));
    }
  }
}

}  // namespace

Mesh LoadObj(const std::filesystem::path& path, const std::string& where) {
  const MappedFile file(path, where);
  const std::string text(reinterpret_cast<const char*>(file.data()), file.size());
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  // Materials come from the scene file, so no .mtl is read (empty mtl text).
  CheckParse(reader, reader.ParseFromString(text, "", config), where);
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  const std::size_t num_positions = attrib.vertices.size() / 3;
  const std::size_t num_normals = attrib.normals.size() / 3;
  bool normals = num_normals > 0;
  std::size_t corners = 0;
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    for (std::size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f) {
      if (shape.mesh.num_face_vertices[f] != 3) {
        Fail(where, "face " + std::to_string(f) + " of shape '" + shape.name +
                        "' was not triangulated");
      }
    }
    for (const tinyobj::index_t& idx : shape.mesh.indices) {
      if (idx.vertex_index < 0 || static_cast<std::size_t>(idx.vertex_index) >= num_positions) {
        Fail(where, "a face uses vertex " + std::to_string(idx.vertex_index + 1) +
                        " but the file has " + std::to_string(num_positions) + " vertices");
      }
      if (idx.normal_index >= static_cast<int>(num_normals)) {
        Fail(where, "a face uses normal " + std::to_string(idx.normal_index + 1) +
                        " but the file has " + std::to_string(num_normals) + " normals");
      }
      if (idx.normal_index < 0) normals = false;
      ++corners;
    }
  }
  return normals ? PairedVertices(reader, corners) : SharedPositions(reader, corners);
}

}  // namespace tessera::scene::detail
