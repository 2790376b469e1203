// WriteExr of an A-buffer frame read back through OpenEXR: the fragment
// count, coverage (popcount of the union of masks over the pattern size) and
// overflow channels per pixel, and the front fragment's depth and ids,
// against values computed here from random lists; size mismatches are Errors.
#include <bit>
#include <random>

#include <gtest/gtest.h>

#include "io/io.h"
#include "io/scratch_dir.h"

namespace tessera::io {
namespace {

FragmentBuffer RandomLists(int width, int height, int samples, std::uint32_t seed) {
  std::mt19937 rng(seed);
  FragmentBuffer b;
  b.width = width;
  b.height = height;
  b.pattern = *SamplePattern::Standard(samples);
  b.first.push_back(0);
  for (int p = 0; p < width * height; ++p) {
    const int n = static_cast<int>(rng() % 4);
    for (int k = 0; k < n; ++k) {
      Fragment f;
      f.depth = static_cast<float>(rng() % 1000) / 1000.0f;
      f.mesh_id = rng() % 5;
      f.prim_id = rng() % 100;
      f.coverage = (std::uint64_t{rng()} << 32 | rng()) & b.FullMask();
      if (f.coverage == 0) f.coverage = 1;
      b.fragments.push_back(f);
    }
    b.first.push_back(static_cast<std::uint32_t>(b.fragments.size()));
    b.approximated.push_back(static_cast<std::uint8_t>(rng() % 2));
  }
  return b;
}

TEST(AbufferExr, ChannelsCountCoverageAndFrontFragment) {
  testing::ScratchDir dir;
  for (int samples : {4, 16, 64}) {
    const FragmentBuffer b = RandomLists(7, 5, samples, 3u + samples);
    Image color{7, 5, std::vector<glm::vec4>(35, glm::vec4(0.5f, 0.25f, 1.0f, 1.0f))};
    const auto path = dir / (std::to_string(samples) + "_samples.exr");
    WriteExr(path, color, b);
    const ExrImage read = ReadExr(path);
    for (const char* name : {"R", "G", "B", "A", "Z", "primId", "meshId", "fragments",
                             "coverage", "approximated"}) {
      ASSERT_EQ(read.channels.count(name), 1u) << name;
    }
    for (std::size_t p = 0; p < 35; ++p) {
      const std::uint32_t n = b.first[p + 1] - b.first[p];
      std::uint64_t all = 0;
      for (std::uint32_t i = b.first[p]; i < b.first[p + 1]; ++i) all |= b.fragments[i].coverage;
      EXPECT_EQ(read.channels.at("fragments").uints[p], n);
      EXPECT_FLOAT_EQ(read.channels.at("coverage").values[p],
                      static_cast<float>(std::popcount(all)) / samples);
      EXPECT_EQ(read.channels.at("approximated").uints[p], b.approximated[p]);
      const std::uint32_t mesh = n ? b.fragments[b.first[p]].mesh_id : kNoHit;
      EXPECT_EQ(read.channels.at("meshId").uints[p], mesh);
      if (n) {
        EXPECT_EQ(read.channels.at("Z").values[p], b.fragments[b.first[p]].depth);
      }
    }
  }
}

TEST(AbufferExr, MismatchedSizesAreErrors) {
  testing::ScratchDir dir;
  FragmentBuffer b = RandomLists(4, 4, 8, 1);
  Image color{4, 3, std::vector<glm::vec4>(12)};
  EXPECT_THROW(WriteExr(dir / "a.exr", color, b), Error);
  color = Image{4, 4, std::vector<glm::vec4>(16)};
  b.first.pop_back();
  EXPECT_THROW(WriteExr(dir / "b.exr", color, b), Error);
  EXPECT_TRUE(dir.List().empty());
}

}  // namespace
}  // namespace tessera::io
