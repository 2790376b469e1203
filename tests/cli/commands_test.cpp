// The program end to end on small scenes: render writes the image and the
// stats the contract promises, verify passes with zero unexplained samples and
// writes its report, and the same command twice writes identical bytes.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/run_program.h"

namespace {

namespace fs = std::filesystem;

int RunTessera(const std::string& args, std::string* output = nullptr) {
  tessera::testing::RunResult r = tessera::testing::RunProgram(args);
  if (output) *output = std::move(r.output);
  return r.exit_code;
}

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = tessera::testing::FreshTestDir("tessera-cmd-");
    scene_ = dir_ / "scene.json";
    std::ofstream(scene_) << R"({"image": {"width": 160, "height": 90}, "meshes": [
      {"generate": {"kind": "sphere", "triangles": 2000}, "matrix": [0.6,0,0,-0.7, 0,0.6,0,0, 0,0,0.6,0, 0,0,0,1],
       "material": {"color": [0.9, 0.3, 0.2]}},
      {"generate": {"kind": "cube"}, "matrix": [1,0,0,0.7, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]})";
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_, scene_;
};

TEST_F(Cli, RenderWritesImageAndStats) {
  std::string out;
  ASSERT_EQ(RunTessera("render " + scene_.string() + " -o " + (dir_ / "a.png").string() +
                           " --stats " + (dir_ / "s.json").string(),
                       &out),
            0)
      << out;
  EXPECT_GT(fs::file_size(dir_ / "a.png"), 100u);
  const auto stats = nlohmann::json::parse(ReadAll(dir_ / "s.json"));
  EXPECT_GT(stats["timings_ms"]["frame"].get<double>(), 0.0);
  EXPECT_GT(stats["triangles"]["input"].get<long>(), 2000);
  EXPECT_GT(stats["triangles"]["rasterized"].get<long>(), 0);
  EXPECT_LE(stats["triangles"]["rasterized"].get<long>(), stats["triangles"]["input"].get<long>());
  EXPECT_GE(stats["threads"].get<int>(), 1);
  EXPECT_TRUE(stats["isa"].is_string());
}

TEST_F(Cli, RenderRepeatTimesEveryFrameOfOneRenderer) {
  std::string out;
  const fs::path stats_path = dir_ / "r.json";
  ASSERT_EQ(RunTessera("render " + scene_.string() + " --repeat 3 --stats " +
                           stats_path.string() + " -o " + (dir_ / "r.png").string(),
                       &out),
            0)
      << out;
  EXPECT_NE(out.find("3 frames: first "), std::string::npos) << out;
  const auto stats = nlohmann::json::parse(ReadAll(stats_path));
  ASSERT_TRUE(stats["frames_ms"].is_array());
  ASSERT_EQ(stats["frames_ms"].size(), 3u);
  for (const auto& ms : stats["frames_ms"]) EXPECT_GT(ms.get<double>(), 0.0);
  // The stats are the last frame's; the image is every frame's.
  EXPECT_EQ(stats["timings_ms"]["frame"].get<double>(), stats["frames_ms"][2].get<double>());
  ASSERT_EQ(RunTessera("render " + scene_.string() + " -q -o " + (dir_ / "once.png").string()),
            0);
  EXPECT_EQ(ReadAll(dir_ / "r.png"), ReadAll(dir_ / "once.png"));
  // One frame (the default) writes no frame list.
  ASSERT_EQ(RunTessera("render " + scene_.string() + " -q --stats " + stats_path.string() +
                       " -o " + (dir_ / "once.png").string()),
            0);
  EXPECT_FALSE(nlohmann::json::parse(ReadAll(stats_path)).contains("frames_ms"));
  EXPECT_EQ(RunTessera("render " + scene_.string() + " --repeat 0 -o " +
                           (dir_ / "none.png").string(),
                       &out),
            2);
  EXPECT_NE(out.find("--repeat"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir_ / "none.png"));
}

TEST_F(Cli, RenderIsDeterministicForPngAndExr) {
  for (const char* ext : {".png", ".exr"}) {
    const fs::path a = dir_ / (std::string("a") + ext), b = dir_ / (std::string("b") + ext);
    ASSERT_EQ(RunTessera("render " + scene_.string() + " -q -o " + a.string()), 0);
    ASSERT_EQ(RunTessera("render " + scene_.string() + " -q --threads 1 -o " + b.string()), 0);
    EXPECT_EQ(ReadAll(a), ReadAll(b)) << ext;
  }
}

TEST_F(Cli, VerifyPassesAndReports) {
  for (const char* options :
       {"", "--cull frustum,backface", "--depth u16", "--depth f32", "--subpixel-bits 4"}) {
    std::string out;
    const fs::path report = dir_ / "r.json";
    ASSERT_EQ(RunTessera("verify " + scene_.string() + " " + options + " --json " + report.string(),
                         &out),
              0)
        << options << "\n"
        << out;
    const auto r = nlohmann::json::parse(ReadAll(report));
    EXPECT_EQ(r["samples"].get<long>(), 160 * 90);
    EXPECT_EQ(r["agree"].get<long>() + r["edge"].get<long>() + r["depth_tie"].get<long>() +
                  r["unexplained"].get<long>(),
              160 * 90);
    EXPECT_EQ(r["unexplained"].get<long>(), 0) << options;
    EXPECT_GT(r["agree"].get<long>(), 160 * 90 / 2);
    EXPECT_NE(out.find("unexplained"), std::string::npos);
  }
}

TEST_F(Cli, VerifyRejectsANegativeLimit) {
  std::string out;
  EXPECT_EQ(RunTessera("verify " + scene_.string() + " --max-unexplained -1", &out), 2) << out;
}

TEST_F(Cli, GenWritesAPlyThatInfoReads) {
  std::string out;
  const fs::path ply = dir_ / "cube.ply";
  ASSERT_EQ(RunTessera("gen cube -o " + ply.string(), &out), 0) << out;
  ASSERT_EQ(RunTessera("info " + ply.string(), &out), 0) << out;
  EXPECT_NE(out.find("12"), std::string::npos) << out;
  ASSERT_EQ(RunTessera("gen --list", &out), 0);
  for (const char* name : {"cube", "sphere_100k", "soup_1m", "terrain_2m", "glass"}) {
    EXPECT_NE(out.find(name), std::string::npos) << name;
  }
  EXPECT_EQ(RunTessera("gen no_such_workload -o " + (dir_ / "x.ply").string(), &out), 2);
  EXPECT_FALSE(fs::exists(dir_ / "x.ply"));
}

TEST_F(Cli, SceneShadingIsUsedUnlessTheCommandLineOverridesIt) {
  const fs::path phong_scene = dir_ / "phong.json";
  std::ofstream(phong_scene) << R"({"shading": "phong", "image": {"width": 96, "height": 54},
    "meshes": [{"generate": {"kind": "sphere", "triangles": 800},
                "material": {"ks": 0.6, "shininess": 20}}]})";
  std::string out;
  const auto render = [&](const std::string& extra, const std::string& name) {
    EXPECT_EQ(RunTessera("render " + phong_scene.string() + " -q " + extra + " -o " +
                             (dir_ / name).string(),
                         &out),
              0)
        << out;
    return ReadAll(dir_ / name);
  };
  const std::string from_scene = render("", "scene.png");
  EXPECT_EQ(from_scene, render("--shading phong", "phong.png"));
  EXPECT_NE(from_scene, render("--shading flat", "flat.png"));
}

TEST_F(Cli, ClipWritesTheFigures) {
  std::string out;
  ASSERT_EQ(RunTessera("clip -o " + dir_.string(), &out), 0) << out;
  for (const char* name :
       {"clip-segments.svg", "clip-sutherland-hodgman.svg", "clip-weiler-atherton.svg"}) {
    const std::string svg = ReadAll(dir_ / name);
    EXPECT_NE(svg.find("<svg"), std::string::npos) << name;
    EXPECT_NE(svg.find("</svg>"), std::string::npos) << name;
  }
}

}  // namespace
