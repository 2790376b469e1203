// glTF 2.0 (.gltf and .glb) through the system tinygltf library: every
// TRIANGLES primitive reachable from the default scene (scene 0, or every
// root node when there are no scenes), positions transformed down the node
// hierarchy (matrix or T·R·S), normals by the inverse transpose. Accessor
// ranges are checked here rather than trusted. Images are never decoded.
#include <cstring>
#include <string_view>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <tiny_gltf.h>

#include "scene/detail/loaders.h"

namespace tessera::scene::detail {
namespace {

bool SkipImage(tinygltf::Image*, const int, std::string*, std::string*, int, int,
               const unsigned char*, int, void*) {
  return true;
}

glm::dmat4 NodeMatrix(const tinygltf::Node& node) {
  if (node.matrix.size() == 16) {
    glm::dmat4 m;  // glTF stores matrices column-major, as GLM does
    for (int i = 0; i < 16; ++i) m[i / 4][i % 4] = node.matrix[i];
    return m;
  }
  glm::dmat4 m(1.0);
  if (node.translation.size() == 3) {
    m = glm::translate(m, glm::dvec3(node.translation[0], node.translation[1],
                                     node.translation[2]));
  }
  if (node.rotation.size() == 4) {  // glTF order x y z w; glm::dquat takes w first
    m *= glm::mat4_cast(glm::dquat(node.rotation[3], node.rotation[0], node.rotation[1],
                                   node.rotation[2]));
  }
  if (node.scale.size() == 3) {
    m = glm::scale(m, glm::dvec3(node.scale[0], node.scale[1], node.scale[2]));
  }
  return m;
}

class GltfBuilder {
 public:
  GltfBuilder(const tinygltf::Model& model, const std::string& where, Stats& stats)
      : model_(model), where_(where), stats_(stats) {}

  void Node(int index, const glm::dmat4& parent, int depth) {
    // glTF node graphs are trees; a deeper chain than there are nodes is a cycle.
    if (index < 0 || index >= static_cast<int>(model_.nodes.size())) {
      Fail(where_, "node index " + std::to_string(index) + " is out of range");
    }
    if (depth > static_cast<int>(model_.nodes.size())) Fail(where_, "the node graph has a cycle");
    const tinygltf::Node& node = model_.nodes[index];
    const glm::dmat4 world = parent * NodeMatrix(node);
    if (node.mesh >= 0) {
      if (node.mesh >= static_cast<int>(model_.meshes.size())) {
        Fail(where_, "node " + std::to_string(index) + " uses a missing mesh");
      }
      const tinygltf::Mesh& mesh = model_.meshes[node.mesh];
      for (std::size_t p = 0; p < mesh.primitives.size(); ++p) {
        Primitive(mesh.primitives[p], world, "mesh " + std::to_string(node.mesh) + " primitive " +
                                                 std::to_string(p));
      }
    }
    for (int child : node.children) Node(child, world, depth + 1);
  }

  // Normals survive only if every primitive had them (AppendTransformed).
  Mesh Finish() { return std::move(out_); }

 private:
  struct View {
    const unsigned char* data;
    std::size_t stride;
    std::size_t count;
  };

  // Appends a checked float VEC3 accessor to three SoA arrays. memcpy, since
  // glTF only promises 4-byte alignment of each element.
  static void AppendVec3(const View& v, std::vector<float>& a, std::vector<float>& b,
                         std::vector<float>& c) {
    for (std::size_t i = 0; i < v.count; ++i) {
      float e[3];
      std::memcpy(e, v.data + i * v.stride, sizeof(e));
      a.push_back(e[0]);
      b.push_back(e[1]);
      c.push_back(e[2]);
    }
  }

  // Resolves an accessor to a checked byte range: every element of `count`
  // lies inside its buffer view and buffer.
  View Access(int index, int component, int type, const std::string& what) {
    if (index < 0 || index >= static_cast<int>(model_.accessors.size())) {
      Fail(where_, what + ": accessor " + std::to_string(index) + " is out of range");
    }
    const tinygltf::Accessor& a = model_.accessors[index];
    if (a.sparse.isSparse) Fail(where_, what + ": sparse accessors are not supported");
    if (component >= 0 && a.componentType != component) {
      Fail(where_, what + ": unsupported component type " + std::to_string(a.componentType));
    }
    if (a.type != type) Fail(where_, what + ": unexpected accessor type");
    if (a.bufferView < 0 || a.bufferView >= static_cast<int>(model_.bufferViews.size())) {
      Fail(where_, what + ": accessor has no valid buffer view");
    }
    const tinygltf::BufferView& bv = model_.bufferViews[a.bufferView];
    if (bv.buffer < 0 || bv.buffer >= static_cast<int>(model_.buffers.size())) {
      Fail(where_, what + ": buffer view has no valid buffer");
    }
    const std::vector<unsigned char>& buffer = model_.buffers[bv.buffer].data;
    const int element = tinygltf::GetComponentSizeInBytes(a.componentType) *
                        tinygltf::GetNumComponentsInType(a.type);
    const std::size_t stride = bv.byteStride != 0 ? bv.byteStride : element;
    const std::size_t need = a.count == 0 ? 0 : a.byteOffset + stride * (a.count - 1) + element;
    if (element <= 0 || bv.byteOffset > buffer.size() || bv.byteLength > buffer.size() -
        bv.byteOffset || need > bv.byteLength) {
      Fail(where_, what + ": accessor " + std::to_string(index) +
                       " reaches past the end of its buffer (truncated file?)");
    }
    return {buffer.data() + bv.byteOffset + a.byteOffset, stride, a.count};
  }

  void Primitive(const tinygltf::Primitive& prim, const glm::dmat4& world,
                 const std::string& what) {
    if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) {
      stats_.Add("load.skipped_primitives", 1);
      return;
    }
    const auto pos = prim.attributes.find("POSITION");
    if (pos == prim.attributes.end()) Fail(where_, what + " has no POSITION attribute");
    const View positions = Access(pos->second, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3,
                                  what + " POSITION");
    const auto nrm = prim.attributes.find("NORMAL");
    const bool has_normals = nrm != prim.attributes.end();
    Mesh part;
    AppendVec3(positions, part.x, part.y, part.z);
    if (has_normals) {
      const View normals = Access(nrm->second, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3,
                                  what + " NORMAL");
      if (normals.count != positions.count) Fail(where_, what + ": NORMAL and POSITION differ");
      AppendVec3(normals, part.nx, part.ny, part.nz);
    }
    Indices(prim, positions.count, what, part);
    AppendTransformed(out_, part, world);
  }

  void Indices(const tinygltf::Primitive& prim, std::size_t num_vertices,
               const std::string& what, Mesh& part) {
    if (prim.indices < 0) {  // non-indexed: vertices 0, 1, 2, ...
      for (std::size_t i = 0; i + 2 < num_vertices; i += 3) {
        part.indices.insert(part.indices.end(), {static_cast<std::uint32_t>(i),
                                                 static_cast<std::uint32_t>(i + 1),
                                                 static_cast<std::uint32_t>(i + 2)});
      }
      return;
    }
    const View idx = Access(prim.indices, -1, TINYGLTF_TYPE_SCALAR, what + " indices");
    const int type = model_.accessors[prim.indices].componentType;
    if (idx.count % 3 != 0) {
      Fail(where_, what + ": " + std::to_string(idx.count) + " indices are not whole triangles");
    }
    for (std::size_t i = 0; i < idx.count; ++i) {
      const unsigned char* p = idx.data + i * idx.stride;
      std::uint32_t v = 0;
      if (type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) {
        v = p[0];
      } else if (type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
        std::uint16_t s;
        std::memcpy(&s, p, 2);
        v = s;
      } else if (type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
        std::memcpy(&v, p, 4);
      } else {
        Fail(where_, what + ": index type must be unsigned byte, short or int");
      }
      if (v >= num_vertices) {
        Fail(where_, what + ": index " + std::to_string(i) + " is vertex " + std::to_string(v) +
                         " but the primitive has " + std::to_string(num_vertices) + " vertices");
      }
      part.indices.push_back(v);
    }
  }

  const tinygltf::Model& model_;
  const std::string& where_;
  Stats& stats_;
  Mesh out_;
};

}  // namespace

Mesh LoadGltf(const std::filesystem::path& path, const std::string& where, Stats& stats) {
  if (!std::filesystem::is_regular_file(path)) Fail(where, "file not found");
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&SkipImage, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  const bool binary = path.extension() == ".glb" || path.extension() == ".GLB";
  const bool ok = binary ? loader.LoadBinaryFromFile(&model, &err, &warn, path.string())
                         : loader.LoadASCIIFromFile(&model, &err, &warn, path.string());
  if (!ok || !err.empty()) {
    std::string message = err.empty() ? "cannot parse the file" : err;
    while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) {
      message.pop_back();
    }
    Fail(where, "glTF error: " + message);
  }
  GltfBuilder builder(model, where, stats);
  if (!model.scenes.empty()) {
    const int scene = model.defaultScene >= 0 ? model.defaultScene : 0;
    if (scene >= static_cast<int>(model.scenes.size())) Fail(where, "the default scene is missing");
    for (int node : model.scenes[scene].nodes) builder.Node(node, glm::dmat4(1.0), 0);
  } else {
    std::vector<bool> is_child(model.nodes.size(), false);
    for (const tinygltf::Node& node : model.nodes) {
      for (int child : node.children) {
        if (child >= 0 && child < static_cast<int>(is_child.size())) is_child[child] = true;
      }
    }
    for (std::size_t n = 0; n < model.nodes.size(); ++n) {
      if (!is_child[n]) builder.Node(static_cast<int>(n), glm::dmat4(1.0), 0);
    }
  }
  return builder.Finish();
}

}  // namespace tessera::scene::detail
