// The A-buffer resolve and the multisample resolve against independent
// references: front-to-back "over" with coverage weights computed by hand,
// the 1-sample opaque A-buffer resolving to the z-buffer's image bit for
// bit, and MSAA 16 of an edge closer to the analytic pixel coverage (a fine
// numerical integral) than 1 sample; malformed buffers are Errors.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "raster/raster.h"
#include "shade/shade.h"

namespace tessera::shade {
namespace {

// Two one-triangle instances, red and blue, in front of the default camera.
scene::Scene TwoColours() {
  scene::Scene s;
  s.width = 1;
  s.height = 1;
  scene::Mesh m;
  m.x = {-1, 1, 0};
  m.y = {-1, -1, 1};
  m.z = {0, 0, 0};
  m.indices = {0, 1, 2};
  s.meshes.push_back(m);
  s.instances.push_back({0, glm::dmat4(1.0), {glm::vec3(1, 0, 0), 0.5f}});
  s.instances.push_back({0, glm::dmat4(1.0), {glm::vec3(0, 0, 1), 1.0f}});
  return s;
}

FragmentBuffer OnePixel(std::vector<Fragment> fragments) {
  FragmentBuffer b;
  b.width = b.height = 1;
  b.pattern = *SamplePattern::Standard(4);
  b.first = {0, static_cast<std::uint32_t>(fragments.size())};
  b.fragments = fragments;
  b.approximated = {0};
  return b;
}

Fragment Make(std::uint32_t mesh, float alpha, std::uint64_t coverage, float depth) {
  Fragment f;
  f.mesh_id = mesh;
  f.prim_id = 0;
  f.alpha = alpha;
  f.coverage = coverage;
  f.depth = f.depth_far = depth;
  return f;
}

TEST(Resolve, CompositesFrontToBackWithCoverageWeights) {
  const scene::Scene s = TwoColours();
  ShadeOptions o;
  o.shading = Shading::kAmbient;  // the colour itself
  // Half-transparent red over samples 0, 1; opaque blue over all four.
  const Image both =
      ResolveFragments(OnePixel({Make(0, 0.5f, 0b0011, 0.9f), Make(1, 1.0f, 0b1111, 0.5f)}), s, o);
  // Samples 0, 1: 0.5·red + 0.5·blue; samples 2, 3: blue; alpha 1 everywhere.
  EXPECT_FLOAT_EQ(both.pixels[0].r, 0.25f);
  EXPECT_FLOAT_EQ(both.pixels[0].g, 0.0f);
  EXPECT_FLOAT_EQ(both.pixels[0].b, 0.75f);
  EXPECT_FLOAT_EQ(both.pixels[0].a, 1.0f);
  // Red alone on half the samples: premultiplied 0.5·0.5 = 0.25 alpha.
  const Image red = ResolveFragments(OnePixel({Make(0, 0.5f, 0b0011, 0.9f)}), s, o);
  EXPECT_FLOAT_EQ(red.pixels[0].r, 0.25f);
  EXPECT_FLOAT_EQ(red.pixels[0].a, 0.25f);
  // An opaque front fragment hides what lies behind it at its samples.
  const Image hidden =
      ResolveFragments(OnePixel({Make(1, 1.0f, 0b1111, 0.9f), Make(0, 0.5f, 0b1111, 0.5f)}), s, o);
  EXPECT_FLOAT_EQ(hidden.pixels[0].r, 0.0f);
  EXPECT_FLOAT_EQ(hidden.pixels[0].b, 1.0f);
}

TEST(Resolve, OpaqueOneSampleABufferResolvesToTheZBufferImage) {
  scene::Scene s;
  s.width = 40;
  s.height = 30;
  s.meshes.push_back(scene::Generate({"sphere", 2000, 1}));
  s.instances.push_back({0, glm::dmat4(1.0), {}});
  RenderOptions o;
  o.method = Method::kABuffer;
  VisibilityBuffer z;
  Stats stats;
  raster::RasterizeReference(s, o, SamplePattern::Center(), z, stats);
  FragmentBuffer f;
  raster::RasterizeABuffer(s, o, SamplePattern::Center(), {&f, nullptr}, stats);
  // The A-buffer's fragments carry stored barycentrics, the z-buffer none
  // (shading derives them): give the z-buffer's samples the fragments' own,
  // so that the two images must agree bit for bit.
  ASSERT_FALSE(z.has_barycentrics());
  z.b1.assign(z.num_samples(), 0.0f);
  z.b2.assign(z.num_samples(), 0.0f);
  for (std::size_t p = 0; p < f.num_pixels(); ++p) {
    if (f.first[p + 1] == f.first[p]) continue;
    z.b1[p] = f.fragments[f.first[p]].b1;
    z.b2[p] = f.fragments[f.first[p]].b2;
  }
  for (Shading mode :
       {Shading::kNone, Shading::kAmbient, Shading::kFlat, Shading::kGouraud, Shading::kPhong}) {
    ShadeOptions so;
    so.shading = mode;
    const Image a = ResolveFragments(f, s, so);
    const Image b = Shade(z, s, so);
    ASSERT_EQ(a.pixels.size(), b.pixels.size());
    for (std::size_t p = 0; p < a.pixels.size(); ++p) {
      ASSERT_EQ(a.pixels[p], b.pixels[p]) << ToString(mode) << " pixel " << p;
    }
  }
}

// The fraction of pixel (x, y) left of the screen line x = x_top + k·y,
// integrated on a 256² grid of cell centres (error below 1/128).
double AnalyticCoverage(int x, int y, double x_top, double k) {
  int inside = 0;
  constexpr int kN = 256;
  for (int j = 0; j < kN; ++j) {
    for (int i = 0; i < kN; ++i) {
      const double px = x + (i + 0.5) / kN, py = y + (j + 0.5) / kN;
      inside += px < x_top + k * py ? 1 : 0;
    }
  }
  return static_cast<double>(inside) / (kN * kN);
}

TEST(Resolve, Msaa16OfAnEdgeIsCloserToAnalyticCoverageThanOneSample) {
  // A plane at z = -1 seen with a 90° square view: screen = (x + 1)/2·W,
  // (1 - y)/2·H. Its right edge runs from (0.1, 1) to (0.5, -1) in the
  // plane, i.e. x_s = 17.6 + 0.2·y_s on a 32² image.
  scene::Scene s;
  s.width = s.height = 32;
  s.camera.eye = {0, 0, 0};
  s.camera.target = {0, 0, -1};
  s.camera.fov_y_deg = 90.0;
  s.camera.near = 0.5;
  scene::Mesh m;
  m.x = {-3, 0.5f, 0.1f, -3};
  m.y = {-1, -1, 1, 1};
  m.z = {-1, -1, -1, -1};
  m.indices = {0, 1, 2, 0, 2, 3};
  s.meshes.push_back(m);
  s.instances.push_back({0, glm::dmat4(1.0), {}});
  const double x_top = (0.1 + 1) / 2 * 32, k = (0.5 - 0.1) / 2 * 32 / 32;
  ShadeOptions so;
  so.shading = Shading::kAmbient;
  std::vector<double> error;
  for (int n : {1, 16}) {
    RenderOptions o;
    o.samples = n;
    VisibilityBuffer z;
    Stats stats;
    raster::RasterizeReference(s, o, *SamplePattern::Standard(n), z, stats);
    const Image img = Shade(z, s, so);
    double sum = 0;
    for (int y = 0; y < 32; ++y) {
      for (int x = 0; x < 32; ++x) {
        sum += std::abs(img.at(x, y).a - AnalyticCoverage(x, y, x_top, k));
      }
    }
    error.push_back(sum / (32 * 32));
  }
  // One sample is wrong by up to a whole pixel along the edge; 16 stratified
  // samples by at most a few sixteenths.
  EXPECT_LT(error[1], 0.5 * error[0]) << error[0] << " vs " << error[1];
}

TEST(Resolve, MalformedFragmentBuffersAreErrors) {
  const scene::Scene s = TwoColours();
  const ShadeOptions o;
  FragmentBuffer b = OnePixel({Make(0, 0.5f, 1, 0.5f)});
  b.first = {0, 2};
  EXPECT_THROW(ResolveFragments(b, s, o), Error);
  b = OnePixel({Make(0, 1.5f, 1, 0.5f)});
  EXPECT_THROW(ResolveFragments(b, s, o), Error);
  b = OnePixel({Make(7, 0.5f, 1, 0.5f)});  // no mesh 7
  EXPECT_THROW(ResolveFragments(b, s, o), Error);
  b = OnePixel({});
  b.pattern.offsets.clear();
  EXPECT_THROW(ResolveFragments(b, s, o), Error);
}

}  // namespace
}  // namespace tessera::shade
