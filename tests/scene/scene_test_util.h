// Helpers shared by the scene tests: a temporary directory that cleans up,
// whole-file writes, error-message assertions and an independent mesh
// comparison and watertightness check (the tests' oracle, not the module's).
#pragma once

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <unistd.h>
#include <vector>

#include "scene/scene.h"

namespace tessera::scene::testing {

class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    path_ = std::filesystem::temp_directory_path() /
            ("tessera-scene-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

inline void WriteText(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

inline std::string ReadBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// The message of the tessera::Error that `body` throws ("" if none).
inline std::string ErrorOf(const std::function<void()>& body) {
  try {
    body();
  } catch (const tessera::Error& e) {
    return e.what();
  }
  return "";
}

/// Asserts that `body` throws tessera::Error whose message has every part.
#define EXPECT_ERROR(body, ...)                                                  \
  do {                                                                           \
    const std::string message_ = ::tessera::scene::testing::ErrorOf([&] { body; }); \
    EXPECT_FALSE(message_.empty()) << "no tessera::Error thrown";                \
    for (const std::string& part_ : std::vector<std::string>{__VA_ARGS__}) {     \
      EXPECT_NE(message_.find(part_), std::string::npos)                         \
          << "message '" << message_ << "' lacks '" << part_ << "'";             \
    }                                                                            \
  } while (0)

/// Loads `bytes` written to `path`: passes if a mesh comes back or a
/// tessera::Error naming the file is thrown; any other exception fails.
inline void ExpectLoadsOrNamedError(const std::filesystem::path& path, const std::string& bytes) {
  WriteText(path, bytes);
  Stats stats;
  try {
    LoadMesh(path, LoadOptions{}, stats);
  } catch (const tessera::Error& e) {
    EXPECT_NE(std::string(e.what()).find(path.filename().string()), std::string::npos)
        << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << bytes.size() << " bytes: not a tessera::Error: " << e.what();
  }
}

inline Mesh LoadPath(const std::filesystem::path& path, LoadOptions options = {}) {
  Stats stats;
  return LoadMesh(path, options, stats);
}

inline void ExpectSameMesh(const Mesh& a, const Mesh& b) {
  ASSERT_EQ(a.num_vertices(), b.num_vertices());
  ASSERT_EQ(a.indices, b.indices);
  ASSERT_EQ(a.has_normals(), b.has_normals());
  for (std::size_t i = 0; i < a.num_vertices(); ++i) {
    ASSERT_EQ(a.x[i], b.x[i]) << i;
    ASSERT_EQ(a.y[i], b.y[i]) << i;
    ASSERT_EQ(a.z[i], b.z[i]) << i;
    if (a.has_normals()) {
      ASSERT_EQ(a.nx[i], b.nx[i]) << i;
      ASSERT_EQ(a.ny[i], b.ny[i]) << i;
      ASSERT_EQ(a.nz[i], b.nz[i]) << i;
    }
  }
}

inline glm::dvec3 Position(const Mesh& m, std::uint32_t v) { return {m.x[v], m.y[v], m.z[v]}; }

/// Closed and consistently oriented: every directed edge appears exactly once
/// and its reverse exactly once (each undirected edge is shared by exactly two
/// triangles that traverse it in opposite directions).
inline bool IsWatertight(const Mesh& m) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  for (std::size_t t = 0; t < m.num_triangles(); ++t) {
    for (int k = 0; k < 3; ++k) {
      ++directed[{m.indices[3 * t + k], m.indices[3 * t + (k + 1) % 3]}];
    }
  }
  for (const auto& [edge, count] : directed) {
    if (count != 1) return false;
    const auto reverse = directed.find({edge.second, edge.first});
    if (reverse == directed.end() || reverse->second != 1) return false;
  }
  return true;
}

/// Signed volume by the divergence theorem: Σ det(a, b, c) / 6. Positive when
/// a closed mesh's triangles wind counter-clockwise seen from outside.
inline double SignedVolume(const Mesh& m) {
  double volume = 0.0;
  for (std::size_t t = 0; t < m.num_triangles(); ++t) {
    const glm::dvec3 a = Position(m, m.indices[3 * t]), b = Position(m, m.indices[3 * t + 1]),
                     c = Position(m, m.indices[3 * t + 2]);
    volume += glm::dot(a, glm::cross(b, c)) / 6.0;
  }
  return volume;
}

}  // namespace tessera::scene::testing
