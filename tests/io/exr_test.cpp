// WriteExr read back through OpenEXR (ReadExr): channel names and types, ZIP,
// colour against an independent binary16 rounding, sample 0's depth and ids
// bit for bit (kNoHit included), deterministic bytes, size checks.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "io/io.h"
#include "io/scratch_dir.h"

namespace tessera::io {
namespace {

using testing::ScratchDir;

/// IEEE binary16 round-to-nearest-even of v: 10 fraction bits below the
/// leading one, exponents clamped at -14 (subnormals step by 2^-24), values
/// that round above 65504 become infinity.
float HalfOracle(float v) {
  const double a = std::fabs(static_cast<double>(v));
  if (a == 0.0) return v;
  int exponent = 0;
  std::frexp(a, &exponent);  // a = m · 2^exponent, m in [0.5, 1)
  const double quantum = std::ldexp(1.0, std::max(exponent - 1, -14) - 10);
  double rounded = std::nearbyint(a / quantum) * quantum;
  if (rounded > 65504.0) rounded = INFINITY;
  return static_cast<float>(std::copysign(rounded, static_cast<double>(v)));
}

std::string ReadBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

struct Frame {
  Image color;
  VisibilityBuffer buffer;
};

/// A 4-sample frame whose samples 1-3 differ from sample 0 everywhere, so
/// reading the wrong sample cannot pass.
Frame RandomFrame(int width, int height, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::uniform_int_distribution<std::uint32_t> id(0, 1u << 20);
  Frame f;
  f.color = Image{width, height, {}};
  for (int i = 0; i < width * height; ++i) {
    f.color.pixels.push_back({unit(rng), unit(rng) * 3.0f, unit(rng) * 1e-4f, unit(rng)});
  }
  const SamplePattern four{{{0.25, 0.25}, {0.75, 0.25}, {0.25, 0.75}, {0.75, 0.75}}};
  f.buffer.Reset(width, height, four, DepthFormat::kF32Reversed);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const bool hit = (x + y) % 3 != 0;
      for (int s = 0; s < 4; ++s) {
        const std::size_t i = f.buffer.Index(x, y, s);
        f.buffer.depth[i] = s == 0 ? (hit ? unit(rng) : 0.0f) : 2.0f + s;
        f.buffer.mesh_id[i] = s == 0 ? (hit ? id(rng) : kNoHit) : 0xABC00000u + s;
        f.buffer.prim_id[i] = s == 0 ? (hit ? id(rng) : kNoHit) : 0xDEF00000u + s;
      }
    }
  }
  f.color.at(0, 0) = {1.0f, 65504.0f, 70000.0f, 0.0f};  // binary16's edges
  f.color.at(1, 0) = {1e-5f, -0.5f, 3.0e-8f, 1.0f};     // subnormal halves
  return f;
}

TEST(Io, ExrRoundTripsEveryChannelWithItsType) {
  ScratchDir dir;
  const Frame f = RandomFrame(13, 7, 5);
  WriteExr(dir / "frame.exr", f.color, f.buffer);
  const ExrImage exr = ReadExr(dir / "frame.exr");
  ASSERT_EQ(exr.width, 13);
  ASSERT_EQ(exr.height, 7);
  EXPECT_EQ(exr.compression, "zip");
  using Type = ExrChannel::Type;
  const std::map<std::string, Type> expected_types = {
      {"R", Type::kHalf},    {"G", Type::kHalf},      {"B", Type::kHalf},     {"A", Type::kHalf},
      {"Z", Type::kFloat},   {"primId", Type::kUint}, {"meshId", Type::kUint}};
  ASSERT_EQ(exr.channels.size(), expected_types.size());
  for (const auto& [name, type] : expected_types) {
    ASSERT_EQ(exr.channels.count(name), 1u) << name;
    EXPECT_EQ(exr.channels.at(name).type, type) << name;
  }
  const char* const rgba[4] = {"R", "G", "B", "A"};
  for (int y = 0; y < 7; ++y) {
    for (int x = 0; x < 13; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * 13 + x;
      for (int c = 0; c < 4; ++c) {
        const float want = HalfOracle(f.color.at(x, y)[c]);
        EXPECT_EQ(exr.channels.at(rgba[c]).values[i], want) << rgba[c] << " at " << x << "," << y;
      }
      const std::size_t s0 = f.buffer.Index(x, y, 0);
      EXPECT_EQ(exr.channels.at("Z").values[i], f.buffer.depth[s0]);
      EXPECT_EQ(exr.channels.at("primId").uints[i], f.buffer.prim_id[s0]);
      EXPECT_EQ(exr.channels.at("meshId").uints[i], f.buffer.mesh_id[s0]);
    }
  }
  EXPECT_EQ(exr.channels.at("meshId").uints[0], kNoHit);  // (0,0) is a miss
  EXPECT_TRUE(std::isinf(exr.channels.at("B").values[0]));
}

TEST(Io, ExrBytesAreDeterministic) {
  ScratchDir dir;
  const Frame f = RandomFrame(40, 33, 9);  // more than one 16-line ZIP block
  WriteExr(dir / "a.exr", f.color, f.buffer);
  WriteExr(dir / "b.exr", f.color, f.buffer);
  const std::string a = ReadBytes(dir / "a.exr");
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a, ReadBytes(dir / "b.exr"));
}

void ExpectErrorNaming(const std::filesystem::path& path, const Frame& f) {
  try {
    WriteExr(path, f.color, f.buffer);
    ADD_FAILURE() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path.string() + ": ", 0), 0u) << e.what();
  }
}

TEST(Io, ExrRejectsMismatchedSizes) {
  ScratchDir dir;
  const auto path = dir / "bad.exr";
  Frame f = RandomFrame(6, 4, 3);
  Frame shorter = f;
  shorter.color.height = 3;
  shorter.color.pixels.resize(18);
  ExpectErrorNaming(path, shorter);
  Frame missing_pixel = f;
  missing_pixel.color.pixels.pop_back();
  ExpectErrorNaming(path, missing_pixel);
  Frame missing_sample = f;
  missing_sample.buffer.prim_id.pop_back();
  ExpectErrorNaming(path, missing_sample);
  Frame empty;
  ExpectErrorNaming(path, empty);
  EXPECT_TRUE(dir.List().empty());
}

TEST(Io, ReadExrRejectsMissingAndCorruptFiles) {
  ScratchDir dir;
  const auto garbage = dir / "garbage.exr";
  std::ofstream(garbage, std::ios::binary) << "not an OpenEXR file at all";
  for (const auto& path : {dir / "missing.exr", garbage}) {
    try {
      ReadExr(path);
      ADD_FAILURE() << "expected an Error for " << path;
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind(path.string() + ": ", 0), 0u) << e.what();
    }
  }
}

}  // namespace
}  // namespace tessera::io
