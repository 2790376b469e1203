// WritePng against libpng's own reader: sRGB reference levels, rounding
// checked with the inverse transfer function, straight alpha, clamping, row
// order, deterministic bytes, and libpng failures that leave no file.
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "io/io.h"
#include "io/scratch_dir.h"

namespace tessera::io {
namespace {

using testing::ScratchDir;

struct Rgba8 {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> bytes;
  const std::uint8_t* at(int x, int y) const {
    return &bytes[(static_cast<std::size_t>(y) * width + x) * 4];
  }
};

/// Reads with libpng's simplified API; an 8-bit RGBA file read as 8-bit RGBA
/// is passed through untouched.
Rgba8 ReadPng(const std::filesystem::path& path) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  Rgba8 out;
  if (!png_image_begin_read_from_file(&image, path.c_str())) {
    ADD_FAILURE() << "libpng cannot open " << path << ": " << image.message;
    return out;
  }
  image.format = PNG_FORMAT_RGBA;
  out.width = static_cast<int>(image.width);
  out.height = static_cast<int>(image.height);
  out.bytes.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, out.bytes.data(), 0, nullptr)) {
    ADD_FAILURE() << "libpng cannot read " << path << ": " << image.message;
  }
  return out;
}

std::string ReadBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

Image Uniform(int width, int height, glm::vec4 value) {
  Image image{width, height, {}};
  image.pixels.assign(static_cast<std::size_t>(width) * height, value);
  return image;
}

/// The inverse sRGB transfer function (IEC 61966-2-1, encoded → linear): an
/// oracle independent of the forward curve the writer uses.
double DecodeSrgb(double encoded) {
  if (encoded <= 0.04045) return encoded / 12.92;
  return std::pow((encoded + 0.055) / 1.055, 2.4);
}

TEST(Io, PngEncodesSrgbReferenceLevels) {
  ScratchDir dir;
  // Linear 0.5 is 187.5 on the sRGB 8-bit scale → 188; 0.002 lies on the
  // linear segment: 12.92 · 0.002 · 255 = 6.59 → 7.
  Image image{5, 1, {{0, 0, 0, 1}, {0.5f, 0.5f, 0.5f, 1}, {1, 1, 1, 1}, {0.002f, 0.5f, 1, 1},
                     {0, 0, 0, 0.5f}}};
  WritePng(dir / "levels.png", image);
  const Rgba8 png = ReadPng(dir / "levels.png");
  ASSERT_EQ(png.width, 5);
  ASSERT_EQ(png.height, 1);
  const std::uint8_t expected[5][4] = {
      {0, 0, 0, 255}, {188, 188, 188, 255}, {255, 255, 255, 255}, {7, 188, 255, 255},
      {0, 0, 0, 128}};  // alpha is linear: 0.5 · 255 = 127.5 rounds up
  for (int x = 0; x < 5; ++x) {
    for (int c = 0; c < 4; ++c) EXPECT_EQ(png.at(x, 0)[c], expected[x][c]) << x << "," << c;
  }
}

TEST(Io, PngLevelIsTheNearestUnderTheInverseTransfer) {
  ScratchDir dir;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  Image image = Uniform(64, 16, {});
  for (glm::vec4& p : image.pixels) p = {unit(rng), unit(rng), unit(rng) * 0.01f, 1.0f};
  WritePng(dir / "random.png", image);
  const Rgba8 png = ReadPng(dir / "random.png");
  ASSERT_EQ(png.bytes.size(), image.pixels.size() * 4);
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      for (int c = 0; c < 3; ++c) {
        const double v = image.at(x, y)[c];
        const int k = png.at(x, y)[c];
        // k is right iff v lies between the decoded midpoints to k's
        // neighbours (up to the rounding of the decode itself).
        const double below = k > 0 ? DecodeSrgb((k - 0.5) / 255.0) : 0.0;
        const double above = k < 255 ? DecodeSrgb((k + 0.5) / 255.0) : 1.0;
        EXPECT_GE(v, below - 1e-12) << v << " → " << k;
        EXPECT_LE(v, above + 1e-12) << v << " → " << k;
      }
      EXPECT_EQ(png.at(x, y)[3], 255);
    }
  }
}

TEST(Io, PngStoresStraightAlphaFromPremultipliedColour) {
  ScratchDir dir;
  // Premultiplied (0.125, 0.25, 0.5) at alpha 0.5 is straight (0.25, 0.5, 1).
  Image image{3, 1, {{0.125f, 0.25f, 0.5f, 0.5f}, {0.7f, 0.7f, 0.7f, 0.0f}, {0.5f, 0, 0, 1}}};
  WritePng(dir / "alpha.png", image);
  const Rgba8 png = ReadPng(dir / "alpha.png");
  const auto level = [](double linear) {
    return static_cast<int>(std::floor(255.0 * (1.055 * std::pow(linear, 1 / 2.4) - 0.055) + 0.5));
  };
  EXPECT_EQ(png.at(0, 0)[0], level(0.25));
  EXPECT_EQ(png.at(0, 0)[1], level(0.5));
  EXPECT_EQ(png.at(0, 0)[2], 255);
  EXPECT_EQ(png.at(0, 0)[3], 128);
  for (int c = 0; c < 4; ++c) EXPECT_EQ(png.at(1, 0)[c], 0) << "alpha 0 is transparent black";
  EXPECT_EQ(png.at(2, 0)[0], 188);
}

TEST(Io, PngClampsOutOfRangeAndNonFiniteValues) {
  ScratchDir dir;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  Image image{2, 1, {{-1.0f, 2.0f, nan, 1.0f}, {inf, -inf, 0.5f, 3.0f}}};
  WritePng(dir / "clamp.png", image);
  const Rgba8 png = ReadPng(dir / "clamp.png");
  const std::uint8_t expected[2][4] = {{0, 255, 0, 255}, {255, 0, 188, 255}};
  for (int x = 0; x < 2; ++x) {
    for (int c = 0; c < 4; ++c) EXPECT_EQ(png.at(x, 0)[c], expected[x][c]) << x << "," << c;
  }
}

TEST(Io, PngRowsRunTopToBottom) {
  ScratchDir dir;
  Image image = Uniform(3, 4, {});
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 3; ++x) image.at(x, y) = {x == 0 ? 1.0f : 0.0f, y / 3.0f, 0, 1};
  }
  WritePng(dir / "rows.png", image);
  const Rgba8 png = ReadPng(dir / "rows.png");
  ASSERT_EQ(png.width, 3);
  ASSERT_EQ(png.height, 4);
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 3; ++x) EXPECT_EQ(png.at(x, y)[0], x == 0 ? 255 : 0);
    if (y > 0) {
      EXPECT_GT(png.at(1, y)[1], png.at(1, y - 1)[1]) << "row " << y;
    }
  }
  EXPECT_EQ(png.at(1, 0)[1], 0);
  EXPECT_EQ(png.at(1, 3)[1], 255);
}

TEST(Io, PngBytesAreDeterministicAndCarryNoTime) {
  ScratchDir dir;
  Image image = Uniform(17, 9, {0.3f, 0.6f, 0.9f, 0.75f});
  image.at(4, 5) = {1, 0, 0, 1};
  WritePng(dir / "a.png", image);
  WritePng(dir / "b.png", image);
  const std::string a = ReadBytes(dir / "a.png");
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a, ReadBytes(dir / "b.png"));
  // Walk the chunk list (8-byte signature, then length·type·data·crc).
  std::vector<std::string> types;
  for (std::size_t at = 8; at + 8 <= a.size();) {
    const auto byte = [&](std::size_t i) {
      return static_cast<std::uint32_t>(static_cast<unsigned char>(a[at + i]));
    };
    const std::uint32_t length = byte(0) << 24 | byte(1) << 16 | byte(2) << 8 | byte(3);
    types.push_back(a.substr(at + 4, 4));
    at += 12 + length;
  }
  ASSERT_FALSE(types.empty());
  EXPECT_EQ(types.front(), "IHDR");
  EXPECT_EQ(types.back(), "IEND");
  EXPECT_EQ(std::count(types.begin(), types.end(), "tIME"), 0);
  EXPECT_EQ(std::count(types.begin(), types.end(), "sRGB"), 1);
}

TEST(Io, PngRejectsInconsistentImagesBeforeWriting) {
  ScratchDir dir;
  const auto path = dir / "bad.png";
  Image short_image = Uniform(4, 4, {1, 1, 1, 1});
  short_image.pixels.pop_back();
  for (const Image& image : {short_image, Image{0, 3, {}}, Image{-2, -2, {}}}) {
    try {
      WritePng(path, image);
      ADD_FAILURE() << "expected an Error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    }
  }
  EXPECT_TRUE(dir.List().empty());
}

TEST(Io, PngLibpngFailureLeavesNoFileAndKeepsTheOldOne) {
  ScratchDir dir;
  const auto path = dir / "keep.png";
  WritePng(path, Uniform(2, 2, {0.5f, 0.5f, 0.5f, 1}));
  const std::string before = ReadBytes(path);
  // libpng refuses widths above its default user limit of 10^6 pixels in
  // png_set_IHDR, i.e. after the temporary file has been opened.
  const Image too_wide = Uniform(1'000'001, 1, {1, 1, 1, 1});
  try {
    WritePng(path, too_wide);
    ADD_FAILURE() << "expected an Error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind(path.string() + ": ", 0), 0u) << message;
    EXPECT_NE(message.find("PNG"), std::string::npos) << message;
  }
  EXPECT_EQ(dir.List(), std::vector<std::string>{"keep.png"});
  EXPECT_EQ(ReadBytes(path), before);
}

}  // namespace
}  // namespace tessera::io
