// Every writer of io is atomic: a write that fails part way leaves neither
// the file nor its temporary, a missing directory is an Error naming the
// path with nothing created, and a failed write keeps the existing file.
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "io/io.h"
#include "io/scratch_dir.h"

namespace tessera::io {
namespace {

using testing::ScratchDir;

std::string ReadBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

struct Writer {
  const char* name;
  std::function<void(const std::filesystem::path&)> write;
};

std::vector<Writer> AllWriters() {
  Image image{2, 2, std::vector<glm::vec4>(4, glm::vec4(0.5f, 0.25f, 1.0f, 1.0f))};
  VisibilityBuffer buffer;
  buffer.Reset(2, 2, SamplePattern::Center(), DepthFormat::kF32);
  return {{"png", [image](const auto& path) { WritePng(path, image); }},
          {"exr", [image, buffer](const auto& path) { WriteExr(path, image, buffer); }},
          {"json", [](const auto& path) { WriteJson(path, {{"frames", 1}}); }}};
}

TEST(Io, WriterThatThrowsMidwayLeavesNoFileAndNoTemporary) {
  ScratchDir dir;
  const auto path = dir / "out.bin";
  EXPECT_THROW(WriteFileAtomically(path,
                                   [](const std::filesystem::path& tmp) {
                                     std::ofstream(tmp, std::ios::binary) << "half a file";
                                     Fail("out.bin", "failed part way");
                                   }),
               Error);
  EXPECT_TRUE(dir.List().empty());
}

TEST(Io, WritingIntoAMissingDirectoryNamesThePathAndCreatesNothing) {
  for (const Writer& writer : AllWriters()) {
    ScratchDir dir;
    const auto path = dir / "missing" / (std::string("frame.") + writer.name);
    try {
      writer.write(path);
      ADD_FAILURE() << writer.name << ": expected an Error";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind(path.string() + ": ", 0), 0u) << e.what();
    }
    EXPECT_TRUE(dir.List().empty()) << writer.name;
  }
}

TEST(Io, EveryWriterReplacesTheFileAndLeavesNoTemporary) {
  for (const Writer& writer : AllWriters()) {
    ScratchDir dir;
    const auto path = dir / (std::string("frame.") + writer.name);
    std::ofstream(path, std::ios::binary) << "old";
    writer.write(path);
    const std::string bytes = ReadBytes(path);
    EXPECT_NE(bytes, "old") << writer.name;
    EXPECT_GT(bytes.size(), 10u) << writer.name;
    EXPECT_EQ(dir.List(), std::vector<std::string>{path.filename().string()}) << writer.name;
  }
}

TEST(Io, FailedWriteKeepsTheExistingFile) {
  ScratchDir dir;
  const auto path = dir / "kept.json";
  WriteJson(path, {{"version", 1}});
  const std::string before = ReadBytes(path);
  EXPECT_THROW(WriteFileAtomically(path,
                                   [](const std::filesystem::path& tmp) {
                                     std::ofstream(tmp, std::ios::binary) << "{\"trunc";
                                     throw Error("kept.json: interrupted");
                                   }),
               Error);
  EXPECT_EQ(ReadBytes(path), before);
  EXPECT_EQ(dir.List(), std::vector<std::string>{"kept.json"});
}

}  // namespace
}  // namespace tessera::io
