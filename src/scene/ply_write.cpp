// WritePly: binary little-endian PLY, float x y z (+ nx ny nz) per vertex and
// "property list uchar uint vertex_indices" triangles, written atomically so
// a reader never sees a partial file.
#include <bit>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <vector>

#include "scene/scene.h"

namespace tessera::scene {
namespace {

template <typename T>
void PutLittle(std::vector<char>& out, T value) {
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) {
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  }
  out.insert(out.end(), bytes, bytes + sizeof(T));
}

}  // namespace

void WritePly(const Mesh& mesh, const std::filesystem::path& path) {
  const bool normals = mesh.has_normals();
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by tessera\n";
  header += "element vertex " + std::to_string(mesh.num_vertices()) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  if (normals) header += "property float nx\nproperty float ny\nproperty float nz\n";
  header += "element face " + std::to_string(mesh.num_triangles()) + "\n";
  header += "property list uchar uint vertex_indices\nend_header\n";

  WriteFileAtomically(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    // Encode in bounded chunks: a few MiB in memory however big the mesh is.
    constexpr std::size_t kChunk = 1u << 16;
    std::vector<char> buffer;
    buffer.reserve(kChunk * 25);
    auto flush = [&] {
      out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
      buffer.clear();
    };
    for (std::size_t i = 0; i < mesh.num_vertices(); ++i) {
      PutLittle(buffer, mesh.x[i]);
      PutLittle(buffer, mesh.y[i]);
      PutLittle(buffer, mesh.z[i]);
      if (normals) {
        PutLittle(buffer, mesh.nx[i]);
        PutLittle(buffer, mesh.ny[i]);
        PutLittle(buffer, mesh.nz[i]);
      }
      if ((i + 1) % kChunk == 0) flush();
    }
    flush();
    for (std::size_t t = 0; t < mesh.num_triangles(); ++t) {
      buffer.push_back(3);
      for (int k = 0; k < 3; ++k) PutLittle(buffer, mesh.indices[3 * t + k]);
      if ((t + 1) % kChunk == 0) flush();
    }
    flush();
    out.close();
    if (!out) throw Error(path.string() + ": write failed");
  });
}

}  // namespace tessera::scene
