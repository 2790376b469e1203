// `tessera render --method abuffer` end to end: a transparent shell over an
// opaque sphere renders to PNG and EXR at every coverage-bit count, the
// stats carry the A-buffer's counters, the EXR its fragment channels, the
// same command twice writes identical bytes, and bad sample counts fail.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/run_program.h"
#include "io/io.h"

namespace {

namespace fs = std::filesystem;

class ABufferCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = tessera::testing::FreshTestDir("tessera-abuf-");
    scene_ = dir_ / "scene.json";
    std::ofstream(scene_) << R"({"image": {"width": 96, "height": 54}, "meshes": [
      {"generate": {"kind": "sphere", "triangles": 2000}, "material": {"color": [0.9, 0.6, 0.3]}},
      {"generate": {"kind": "sphere", "triangles": 2000},
       "matrix": [1.3,0,0,0, 0,1.3,0,0, 0,0,1.3,0, 0,0,0,1],
       "material": {"color": [0.5, 0.7, 0.9], "opacity": 0.3}}]})";
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Render(const std::string& args, const std::string& out) {
    return "render " + scene_.string() + " -q " + args + " -o " + (dir_ / out).string();
  }
  fs::path dir_, scene_;
};

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST_F(ABufferCli, RendersEveryCoverageBitCountWithStatsAndChannels) {
  for (int n : {1, 8, 16, 32, 64}) {
    const std::string exr = std::string("a") += std::to_string(n) + ".exr";
    const fs::path stats = dir_ / (std::string("s") += std::to_string(n) + ".json");
    const auto r = tessera::testing::RunProgram(
        Render("--method abuffer --abuffer-budget 32 --samples " + std::to_string(n) +
                   " --stats " + stats.string(),
               exr));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const nlohmann::json j = nlohmann::json::parse(ReadAll(stats));
    EXPECT_EQ(j["engine"], "abuffer");
    EXPECT_GT(j["abuffer"]["fragments"].get<std::int64_t>(), 96 * 54 / 4);
    EXPECT_EQ(j["abuffer"]["overflow_pixels"].get<std::int64_t>(), 0);
    const tessera::io::ExrImage image = tessera::io::ReadExr(dir_ / exr);
    ASSERT_EQ(image.channels.count("fragments"), 1u);
    // The shell's front and the sphere (the shell's back lies behind the
    // opaque sphere at every sample): at least 2 fragments at the centre.
    const std::size_t centre = 27 * 96 + 48;
    EXPECT_GE(image.channels.at("fragments").uints[centre], 2u) << n;
    EXPECT_FLOAT_EQ(image.channels.at("coverage").values[centre], 1.0f);
  }
}

TEST_F(ABufferCli, SameCommandTwiceWritesIdenticalBytesAndBadCountsFail) {
  ASSERT_EQ(tessera::testing::RunProgram(Render("--method abuffer --samples 16", "a.png"))
                .exit_code,
            0);
  ASSERT_EQ(tessera::testing::RunProgram(
                Render("--method abuffer --samples 16 --threads 1 --tile 16", "b.png"))
                .exit_code,
            0);
  EXPECT_EQ(ReadAll(dir_ / "a.png"), ReadAll(dir_ / "b.png"));
  for (const char* bad :
       {"--samples 3", "--samples 128", "--abuffer-budget 0", "--precision double"}) {
    const auto r =
        tessera::testing::RunProgram(Render(std::string("--method abuffer ") + bad, "c.png"));
    EXPECT_NE(r.exit_code, 0) << bad;
    EXPECT_FALSE(fs::exists(dir_ / "c.png")) << bad;
  }
}

TEST_F(ABufferCli, SceneFileMethodAndSamplesApplyUnlessFlagsOverride) {
  const fs::path keyed = dir_ / "keyed.json";
  const std::string text = ReadAll(scene_);
  std::ofstream(keyed) << "{"
                       << R"("method": "abuffer", "precision": "fast", "samples": 16, )"
                       << R"("abuffer_budget": 24, )" << text.substr(1);
  const auto run = [&](const std::string& flags) {
    const fs::path stats = dir_ / "k.json";
    std::string command = "render ";
    for (const std::string& part : {keyed.string(), std::string(" -q "), flags,
                                    std::string(" --stats "), stats.string(),
                                    std::string(" -o "), (dir_ / "k.png").string()}) {
      command += part;
    }
    const auto r = tessera::testing::RunProgram(command);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return nlohmann::json::parse(ReadAll(stats));
  };
  const nlohmann::json from_file = run("");
  EXPECT_EQ(from_file["engine"], "abuffer");
  EXPECT_EQ(from_file["options"]["method"], "abuffer");
  EXPECT_EQ(from_file["options"]["samples"], 16);
  EXPECT_EQ(from_file["options"]["abuffer_budget"], 24);
  // The A-buffer evaluates the exact contract whatever the options say.
  EXPECT_EQ(from_file["options"]["precision"], "fast");
  EXPECT_EQ(from_file["precision"], "exact");
  const nlohmann::json zbuffer = run("--method zbuffer");
  EXPECT_EQ(zbuffer["precision"], "fast");
  const nlohmann::json flags =
      run("--method zbuffer --precision exact --samples 4 --abuffer-budget 9");
  EXPECT_EQ(flags["precision"], "exact");
  EXPECT_EQ(flags["options"]["precision"], "exact");
  EXPECT_EQ(flags["options"]["method"], "zbuffer");
  EXPECT_EQ(flags["options"]["samples"], 4);
  EXPECT_EQ(flags["options"]["abuffer_budget"], 9);
  // A bad value in the file fails naming the file and the key.
  std::ofstream(keyed) << "{" << R"("samples": 12, )" << text.substr(1);
  std::string command = "render ";
  command += keyed.string();
  command += " -q -o ";
  command += (dir_ / "bad.png").string();
  const auto r = tessera::testing::RunProgram(command);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("keyed.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("samples is 12"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "bad.png"));
}

}  // namespace
