// Tests of the shared vocabulary: depth encodings are monotonic and hit their
// ends, option parsing round-trips, atomic writes never leave partial files.
#include "core/core.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <random>
#include <vector>

namespace tessera {
namespace {

constexpr DepthFormat kFormats[] = {DepthFormat::kF32Reversed, DepthFormat::kF32,
                                    DepthFormat::kU24, DepthFormat::kU16};

TEST(Core, DepthFormatNamesRoundTrip) {
  for (DepthFormat f : kFormats) EXPECT_EQ(ParseDepthFormat(ToString(f)), f);
  EXPECT_FALSE(ParseDepthFormat("f64").has_value());
}

TEST(Core, WindowDepthMapsNearAndFarToTheFormatsEnds) {
  for (double near : {1e-4, 0.1, 1.0}) {
    for (double far : {10.0, 100.0, 1e5}) {
      EXPECT_DOUBLE_EQ(WindowDepth(DepthFormat::kF32, near, far, near), 0.0);
      EXPECT_DOUBLE_EQ(WindowDepth(DepthFormat::kF32, near, far, far), 1.0);
      EXPECT_DOUBLE_EQ(WindowDepth(DepthFormat::kF32Reversed, near, far, near), 1.0);
      EXPECT_NEAR(WindowDepth(DepthFormat::kF32Reversed, near, far, far), 0.0, 1e-15);
    }
  }
}

TEST(Core, StoredDepthOrderFollowsViewDepthForEveryFormat) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> w(0.1, 100.0);
  for (DepthFormat f : kFormats) {
    for (int i = 0; i < 10000; ++i) {
      double a = w(rng), b = w(rng);
      if (a > b) std::swap(a, b);
      const float da = StoreDepth(f, WindowDepth(f, 0.1, 100.0, a));
      const float db = StoreDepth(f, WindowDepth(f, 0.1, 100.0, b));
      // Nearer never stores as farther; quantization may make them equal.
      EXPECT_FALSE(DepthCloser(f, db, da)) << ToString(f) << " " << a << " " << b;
    }
  }
}

TEST(Core, IntegerFormatsQuantizeToTheirLevels) {
  const double step24 = 1.0 / ((1 << 24) - 1);
  EXPECT_EQ(StoreDepth(DepthFormat::kU24, 0.0), 0.0f);
  EXPECT_EQ(StoreDepth(DepthFormat::kU24, 1.0), 1.0f);
  EXPECT_EQ(StoreDepth(DepthFormat::kU16, 0.5 / 65535.0 * 0.99), 0.0f);
  EXPECT_DOUBLE_EQ(DepthResolution(DepthFormat::kU24, 0.3), step24);
  EXPECT_DOUBLE_EQ(DepthResolution(DepthFormat::kU16, 0.3), 1.0 / 65535.0);
  // Values outside [0,1] from rounding clamp rather than wrap.
  EXPECT_EQ(StoreDepth(DepthFormat::kU16, 1.0000001), 1.0f);
  EXPECT_EQ(StoreDepth(DepthFormat::kU16, -1e-9), 0.0f);
}

TEST(Core, FloatResolutionIsTheSpacingAtThatDepth) {
  EXPECT_DOUBLE_EQ(DepthResolution(DepthFormat::kF32, 1.0), std::ldexp(1.0, -23));
  EXPECT_DOUBLE_EQ(DepthResolution(DepthFormat::kF32Reversed, 0.25), std::ldexp(1.0, -25));
}

TEST(Core, ClearDepthIsNeverCloserThanAStoredDepth) {
  for (DepthFormat f : kFormats) {
    // Not too close to far: u16 rounds w = 99.9 (d = 1 - 1e-6) up to the clear value.
    for (double w : {0.1, 1.0, 50.0}) {
      const float d = StoreDepth(f, WindowDepth(f, 0.1, 100.0, w));
      EXPECT_TRUE(DepthCloser(f, d, ClearDepth(f))) << ToString(f) << " w=" << w;
    }
    EXPECT_FALSE(DepthCloser(f, ClearDepth(f), StoreDepth(f, WindowDepth(f, 0.1, 100.0, 100.0))));
  }
}

TEST(Core, CullSetsParseAndPrint) {
  EXPECT_EQ(ParseCull("none"), kCullNone);
  EXPECT_EQ(ParseCull("backface,frustum"), kCullBackface | kCullFrustum);
  EXPECT_EQ(CullToString(kCullBackface | kCullFrustum), "frustum,backface");
  EXPECT_EQ(ParseCull(CullToString(0xF)), 0xFu);
  EXPECT_FALSE(ParseCull("backfce").has_value());
  EXPECT_FALSE(ParseCull("frustum,").has_value());
}

TEST(Core, VisibilityBufferResetClearsEverySample) {
  SamplePattern four{{{0.25, 0.25}, {0.75, 0.25}, {0.25, 0.75}, {0.75, 0.75}}};
  VisibilityBuffer vb;
  vb.Reset(5, 3, four, DepthFormat::kF32);
  EXPECT_EQ(vb.num_samples(), 60u);
  EXPECT_EQ(vb.Index(4, 2, 3), 59u);
  for (std::size_t i = 0; i < vb.num_samples(); ++i) {
    EXPECT_EQ(vb.mesh_id[i], kNoHit);
    EXPECT_EQ(vb.depth[i], 1.0f);
  }
  EXPECT_EQ(vb.SamplePosition(2, 1, 1), glm::dvec2(2.75, 1.25));
}

TEST(Core, StatsMergeSumsCountsAndTimes) {
  Stats a, b;
  a.Add("triangles.input", 3);
  b.Add("triangles.input", 4);
  b.timings_ms["frame"] = 2.0;
  a.Merge(b);
  EXPECT_EQ(a.counts["triangles.input"], 7);
  EXPECT_EQ(a.timings_ms["frame"], 2.0);
}

std::filesystem::path TempDir() {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("tessera-core-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(Core, AtomicWriteLeavesNoFileWhenTheWriterFails) {
  const auto dir = TempDir();
  const auto path = dir / "out.txt";
  std::filesystem::remove(path);
  EXPECT_THROW(WriteFileAtomically(path,
                                   [](const std::filesystem::path& tmp) {
                                     std::ofstream(tmp) << "partial";
                                     throw Error("writer failed");
                                   }),
               Error);
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

TEST(Core, AtomicWriteKeepsTheOldFileWhenTheWriterFails) {
  const auto dir = TempDir();
  const auto path = dir / "keep.txt";
  std::ofstream(path) << "old";
  EXPECT_THROW(WriteFileAtomically(path,
                                   [](const std::filesystem::path& tmp) {
                                     std::ofstream(tmp) << "new";
                                     throw Error("late failure");
                                   }),
               Error);
  std::ifstream in(path);
  std::string content;
  in >> content;
  EXPECT_EQ(content, "old");
  WriteFileAtomically(path, [](const std::filesystem::path& tmp) { std::ofstream(tmp) << "new"; });
  std::ifstream again(path);
  again >> content;
  EXPECT_EQ(content, "new");
  std::filesystem::remove_all(dir);
}

TEST(Core, ABufferOrderNamesRoundTrip) {
  for (ABufferOrder o : {ABufferOrder::kExact, ABufferOrder::kZmin}) {
    EXPECT_EQ(ParseABufferOrder(ToString(o)), o);
  }
  EXPECT_FALSE(ParseABufferOrder("carpenter").has_value());
  EXPECT_EQ(RenderOptions{}.abuffer_order, ABufferOrder::kExact);
}

// Two pixels of three fragments over 4 samples: pixel 0 in list order,
// pixel 1 a crossing pixel whose per-sample depths reverse the list at
// sample 2 and tie fragment 0 with 1 at sample 1 and with 2 at sample 3
// (ids decide).
FragmentBuffer CrossingBuffer() {
  FragmentBuffer b;
  b.width = 2;
  b.height = 1;
  b.pattern = *SamplePattern::Standard(4);
  b.depth_format = DepthFormat::kF32;  // nearer is smaller
  const auto fragment = [](std::uint32_t prim, std::uint64_t coverage, float near, float far) {
    Fragment f;
    f.mesh_id = 0;
    f.prim_id = prim;
    f.coverage = coverage;
    f.depth = near;
    f.depth_far = far;
    f.alpha = 0.5f;
    return f;
  };
  for (int p = 0; p < 2; ++p) {
    b.fragments.push_back(fragment(7, 0b1111, 0.1f, 0.4f));
    b.fragments.push_back(fragment(5, 0b0110, 0.2f, 0.3f));
    b.fragments.push_back(fragment(2, 0b1100, 0.25f, 0.35f));
  }
  b.first = {0, 3, 6};
  b.approximated = {0, 0};
  b.crossing_pixels = {1};
  b.crossing_first = {0, 12};
  // Fragment j's depth at sample s; -1 where it does not cover s.
  b.crossing_depth = {0.1f,  0.2f,  0.4f,  0.3f,   // prim 7
                      -1.0f, 0.2f,  0.3f,  -1.0f,  // prim 5
                      -1.0f, -1.0f, 0.35f, 0.3f};  // prim 2
  return b;
}

TEST(Core, SampleOrderIsEachSamplesDepthOrderInCrossingPixels) {
  const FragmentBuffer b = CrossingBuffer();
  EXPECT_TRUE(b.CrossingProblem().empty()) << b.CrossingProblem();
  EXPECT_EQ(b.CrossingIndex(0), -1);
  EXPECT_EQ(b.CrossingIndex(1), 0);
  std::vector<std::uint32_t> order;
  const std::vector<std::vector<std::uint32_t>> list = {{0}, {0, 1}, {0, 1, 2}, {0, 2}};
  const std::vector<std::vector<std::uint32_t>> crossing = {{3}, {4, 3}, {4, 5, 3}, {5, 3}};
  for (int s = 0; s < 4; ++s) {
    b.SampleOrder(0, s, order);
    EXPECT_EQ(order, list[static_cast<std::size_t>(s)]) << "sample " << s;
    b.SampleOrder(1, s, order);
    EXPECT_EQ(order, crossing[static_cast<std::size_t>(s)]) << "sample " << s;
  }
}

TEST(Core, CrossingProblemNamesMalformedArrays) {
  const FragmentBuffer good = CrossingBuffer();
  FragmentBuffer b = good;
  b.crossing_depth.pop_back();
  EXPECT_NE(b.CrossingProblem().find("not indexed"), std::string::npos) << b.CrossingProblem();
  b = good;
  b.crossing_pixels = {2};
  EXPECT_NE(b.CrossingProblem().find("out of order or range"), std::string::npos);
  b = good;
  b.crossing_first = {0, 8};
  b.crossing_depth.resize(8);
  EXPECT_NE(b.CrossingProblem().find("one depth per fragment"), std::string::npos);
  b = good;
  b.crossing_depth[5] = std::nanf("");
  EXPECT_NE(b.CrossingProblem().find("NaN"), std::string::npos);
  b = good;
  b.crossing_pixels.clear();
  b.crossing_first = {0};
  b.crossing_depth.clear();
  EXPECT_TRUE(b.CrossingProblem().empty());
}

}  // namespace
}  // namespace tessera
