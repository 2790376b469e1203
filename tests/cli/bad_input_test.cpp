// The program on bad input: every case exits 2, says which file and what is
// wrong, and leaves no output file behind (not even a temporary).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "cli/run_program.h"

namespace {

namespace fs = std::filesystem;

using tessera::testing::RunProgram;
using tessera::testing::RunResult;

class CliBadInput : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = tessera::testing::FreshTestDir("tessera-cli-"); }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path Write(const std::string& name, const std::string& content) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << content;
    return p;
  }
  /// A scene around one mesh file, with `camera` spliced into the camera object.
  fs::path SceneWithMesh(const std::string& mesh_name, const std::string& camera = "") {
    return Write("scene.json", R"({"camera": {)" + camera +
                                   R"(}, "image": {"width": 64, "height": 36},
                                   "meshes": [{"file": ")" +
                                   mesh_name + R"("}]})");
  }
  fs::path SceneText(const std::string& text) { return Write("scene.json", text); }

  /// Renders `scene` and expects exit 2, a message naming `file_part` and
  /// `problem`, and no output image or temporary in the directory.
  void ExpectRejected(const fs::path& scene, const std::string& file_part,
                      const std::string& problem) {
    const fs::path out = dir_ / "out.png";
    const RunResult r = RunProgram("render " + scene.string() + " -q -o " + out.string());
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(file_part), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(problem), std::string::npos) << r.output;
    for (const auto& entry : fs::directory_iterator(dir_)) {
      EXPECT_EQ(entry.path().string().find("out.png"), std::string::npos)
          << "left " << entry.path();
    }
  }

  fs::path dir_;
};

const char* kPlyHeader =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";

TEST_F(CliBadInput, MissingSceneFile) { ExpectRejected(dir_ / "nope.json", "nope.json", ""); }

TEST_F(CliBadInput, MissingMeshFile) {
  ExpectRejected(SceneWithMesh("absent.ply"), "absent.ply", "");
}

TEST_F(CliBadInput, TruncatedPly) {
  Write("t.ply", std::string(kPlyHeader) + "0 0 0\n1 0 0\n");
  ExpectRejected(SceneWithMesh("t.ply"), "t.ply", "");
}

TEST_F(CliBadInput, IndexOutOfRange) {
  Write("i.ply", std::string(kPlyHeader) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  ExpectRejected(SceneWithMesh("i.ply"), "i.ply", "7");
}

TEST_F(CliBadInput, NonFinitePosition) {
  Write("n.ply", std::string(kPlyHeader) + "0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n");
  ExpectRejected(SceneWithMesh("n.ply"), "n.ply", "");
}

TEST_F(CliBadInput, DropNonFiniteRendersAndWarns) {
  Write("n.ply", std::string(kPlyHeader) + "0 0 0\ninf 0 0\n0 1 0\n3 0 1 2\n");
  const fs::path out = dir_ / "ok.png";
  const RunResult r = RunProgram("render " + SceneWithMesh("n.ply").string() +
                                 " --drop-nonfinite -o " + out.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("dropped 1"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(out));
}

TEST_F(CliBadInput, TruncatedObj) {
  Write("t.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\n");
  ExpectRejected(SceneWithMesh("t.obj"), "t.obj", "");
}

TEST_F(CliBadInput, TruncatedGltf) {
  Write("t.gltf", R"({"asset": {"version": "2.0"}, "meshes": [{"primitives": [)");
  ExpectRejected(SceneWithMesh("t.gltf"), "t.gltf", "");
}

TEST_F(CliBadInput, TruncatedGlb) {
  Write("t.glb", std::string("glTF\x02\x00\x00\x00", 8));
  ExpectRejected(SceneWithMesh("t.glb"), "t.glb", "");
}

TEST_F(CliBadInput, MalformedJson) {
  ExpectRejected(SceneText(R"({"meshes": [)"), "scene.json", "");
}

TEST_F(CliBadInput, UnknownKeyIsNamed) {
  ExpectRejected(SceneText(R"({"meshes": [{"generate": {"kind": "cube"}, "materal": {}}]})"),
                 "scene.json", "materal");
}

TEST_F(CliBadInput, ZeroImageSize) {
  ExpectRejected(SceneText(R"({"image": {"width": 0, "height": 10},
                              "meshes": [{"generate": {"kind": "cube"}}]})"),
                 "scene.json", "width");
}

TEST_F(CliBadInput, NegativeImageSizeFromTheCommandLine) {
  const fs::path scene = SceneText(R"({"meshes": [{"generate": {"kind": "cube"}}]})");
  const RunResult r =
      RunProgram("render " + scene.string() + " --height -5 -o " + (dir_ / "o.png").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "o.png"));
}

TEST_F(CliBadInput, NearNotBeforeFar) {
  Write("c.ply", std::string(kPlyHeader) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  ExpectRejected(SceneWithMesh("c.ply", R"("near": 5, "far": 5)"), "scene.json", "near");
}

TEST_F(CliBadInput, NearNotPositive) {
  Write("c.ply", std::string(kPlyHeader) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  ExpectRejected(SceneWithMesh("c.ply", R"("near": 0)"), "scene.json", "near");
}

TEST_F(CliBadInput, FieldOfViewOutOfRange) {
  Write("c.ply", std::string(kPlyHeader) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  ExpectRejected(SceneWithMesh("c.ply", R"("fov_y_deg": 180)"), "scene.json", "fov");
}

TEST_F(CliBadInput, EyeEqualsTarget) {
  Write("c.ply", std::string(kPlyHeader) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  ExpectRejected(SceneWithMesh("c.ply", R"("eye": [1, 2, 3], "target": [1, 2, 3])"), "scene.json",
                 "");
}

TEST_F(CliBadInput, UpParallelToViewDirection) {
  Write("c.ply", std::string(kPlyHeader) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  ExpectRejected(
      SceneWithMesh("c.ply", R"("eye": [0, 3, 0], "target": [0, 0, 0], "up": [0, 1, 0])"),
      "scene.json", "up");
}

TEST_F(CliBadInput, MeshLargerThanMemory) {
  Write("huge.ply",
        "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000000\n"
        "property float x\nproperty float y\nproperty float z\nelement face 1\n"
        "property list uchar int vertex_indices\nend_header\n");
  ExpectRejected(SceneWithMesh("huge.ply"), "huge.ply", "memory");
}

TEST_F(CliBadInput, UnknownOptionValues) {
  const fs::path scene = SceneText(R"({"meshes": [{"generate": {"kind": "cube"}}]})");
  for (const char* bad : {"--depth f64", "--subpixel-bits 7", "--cull backfce", "--front-face left",
                          "--shading toon"}) {
    const RunResult r =
        RunProgram("render " + scene.string() + " " + bad + " -o " + (dir_ / "o.png").string());
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.output;
    EXPECT_FALSE(fs::exists(dir_ / "o.png")) << bad;
  }
}

TEST_F(CliBadInput, UnknownImageExtensionWritesNothing) {
  const fs::path scene = SceneText(R"({"image": {"width": 32, "height": 18},
                                      "meshes": [{"generate": {"kind": "cube"}}]})");
  const RunResult r = RunProgram("render " + scene.string() + " -o " + (dir_ / "o.bmp").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("o.bmp"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "o.bmp"));
}

}  // namespace
