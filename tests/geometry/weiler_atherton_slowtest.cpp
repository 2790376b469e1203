// Weiler-Atherton against Clipper on tens of thousands of random polygon pairs: lattices
// from 5 x 5 (almost every vertex on another edge) to 65 x 65, and general position.
#include <random>

#include <gtest/gtest.h>

#include "geometry/clip2d.h"
#include "geometry/polygon_oracle.h"

namespace tessera::geometry {
namespace {

TEST(GeometrySlow, WeilerAthertonMatchesClipperOnManyLatticePairs) {
  std::mt19937_64 rng(41);
  for (int n = 0; n < 30000; ++n) {
    const double r = n % 3 == 0 ? 2.5 : n % 3 == 1 ? 8 : 32;
    std::uniform_int_distribution<int> g(-int(r / 2), int(r / 2));
    const Polygon a = testing::RandomPolygon(rng, {g(rng) + 0.13, g(rng) + 0.29}, r, 30);
    const Polygon b = testing::RandomPolygon(rng, {g(rng) + 0.21, g(rng) + 0.07}, r, 30);
    if (a.empty() || b.empty()) continue;
    testing::CheckAgainstClipper(a, b, std::int64_t{1} << 40, false, "lattice", n);
    if (::testing::Test::HasFailure()) break;
  }
}

TEST(GeometrySlow, WeilerAthertonMatchesClipperInGeneralPositionAtScale) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double r = 1e8;
  for (int n = 0; n < 3000; ++n) {
    const Polygon a = testing::RandomPolygon(rng, {u(rng) * r + 0.37, u(rng) * r}, r, 80);
    const Polygon b = testing::RandomPolygon(rng, {u(rng) * r + 0.73, u(rng) * r}, r, 80);
    if (a.empty() || b.empty()) continue;
    testing::CheckAgainstClipper(a, b, std::int64_t{1} << 20, true, "general", n);
    if (::testing::Test::HasFailure()) break;
  }
}

}  // namespace
}  // namespace tessera::geometry
