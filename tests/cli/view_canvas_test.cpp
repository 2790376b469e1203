// The viewer's sRGB encoder (cli/view.h): its table-and-scan lookup gives
// the level of the encoder's own definition, the number of thresholds
// decode((k - 1/2) / 255) at or below the value, counted one by one here,
// on random values, on every threshold and its neighbouring doubles, and on
// values outside [0, 1], infinities and NaN.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "cli/view.h"

namespace tessera::cli::view {
namespace {

// IEC 61966-2-1's decode, as the definition states it.
double Decode(double encoded) {
  return encoded <= 0.04045 ? encoded / 12.92 : std::pow((encoded + 0.055) / 1.055, 2.4);
}

std::uint32_t CountedLevel(double linear) {
  if (std::isnan(linear)) return 255;
  std::uint32_t level = 0;
  for (int k = 1; k < 256; ++k) level += Decode((k - 0.5) / 255.0) <= linear ? 1 : 0;
  return level;
}

TEST(CliViewCanvas, SrgbLevelsAreTheCountOfThresholdsBelow) {
  const SrgbEncoder encoder;
  std::vector<double> values = {0.0, -0.0, 1.0, -1e-300, 1e-300, 2.0, -5.0,
                                std::numeric_limits<double>::infinity(),
                                -std::numeric_limits<double>::infinity(),
                                std::numeric_limits<double>::quiet_NaN()};
  for (const double t : encoder.thresholds()) {
    values.push_back(t);
    values.push_back(std::nextafter(t, 0.0));
    values.push_back(std::nextafter(t, 2.0));
  }
  for (int i = 0; i <= 4096; ++i) {  // the table's cell edges and their neighbours
    values.push_back(i / 4096.0);
    values.push_back(std::nextafter(i / 4096.0, -1.0));
  }
  std::mt19937_64 rng(255);
  std::uniform_real_distribution<double> u(-0.05, 1.05);
  for (int i = 0; i < 100000; ++i) values.push_back(u(rng));
  std::uniform_real_distribution<double> dark(0.0, 0.01);  // where the thresholds crowd
  for (int i = 0; i < 100000; ++i) values.push_back(dark(rng));
  for (const double v : values) ASSERT_EQ(encoder.Level(v), CountedLevel(v)) << v;
}

}  // namespace
}  // namespace tessera::cli::view
