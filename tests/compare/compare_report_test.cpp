// The report around the classes: identical buffers agree everywhere, depth
// error statistics over same-primitive samples only, the error image's
// colours, and mismatched or inconsistent inputs rejected with Error.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "compare/compare.h"
#include "compare/fixtures.h"

namespace tessera {
namespace {

using compare::SampleClass;
using test::AddScreenQuad;
using test::CompareScene;
using test::EmptyBuffer;
using test::SetHit;

TEST(Compare, IdenticalBuffersAgreeEverywhere) {
  scene::Scene scene = CompareScene();
  const std::uint32_t quad = AddScreenQuad(scene, {8, 32}, {56, 32}, {8, 4}, 2.0);
  const SamplePattern pattern{{{0.25, 0.25}, {0.75, 0.75}}};
  VisibilityBuffer a = EmptyBuffer(scene, DepthFormat::kF32Reversed, pattern);
  std::mt19937 rng(5);
  int hits = 0;
  for (std::size_t i = 0; i < a.num_samples(); ++i) {
    if (rng() % 3 == 0) continue;
    SetHit(a, i, quad, rng() % 2, static_cast<float>(rng() % 1000) / 1000.0f);
    ++hits;
  }
  const compare::Report r = compare::CompareBuffers(a, a, scene, RenderOptions{});
  EXPECT_EQ(r.samples, static_cast<std::int64_t>(a.num_samples()));
  EXPECT_EQ(r.agree, r.samples);
  EXPECT_EQ(r.edge + r.depth_tie + r.unexplained, 0);
  EXPECT_EQ(r.depth_samples, hits);
  EXPECT_EQ(r.depth_error_max, 0.0);
  EXPECT_EQ(r.depth_error_rms, 0.0);
  for (SampleClass c : r.classes) ASSERT_EQ(c, SampleClass::kAgree);
}

TEST(Compare, DepthErrorOverSamplesOfTheSamePrimitiveOnly) {
  scene::Scene scene = CompareScene();
  const std::uint32_t quad = AddScreenQuad(scene, {8, 32}, {56, 32}, {8, 4}, 2.0);
  VisibilityBuffer raster = EmptyBuffer(scene, DepthFormat::kF32);
  VisibilityBuffer truth = EmptyBuffer(scene, DepthFormat::kF32);
  const float truth_depth[] = {0.5f, 0.25f, 0.75f};
  const float raster_depth[] = {0.501f, 0.248f, 0.75f};
  for (int k = 0; k < 3; ++k) {
    const std::size_t i = raster.Index(20 + k, 20, 0);
    SetHit(raster, i, quad, 0, raster_depth[k]);
    SetHit(truth, i, quad, 0, truth_depth[k]);
  }
  // A mismatch with a large depth difference does not count.
  SetHit(raster, raster.Index(40, 28, 0), quad, 1, 0.1f);
  SetHit(truth, truth.Index(40, 28, 0), quad, 0, 0.9f);
  RenderOptions options;
  options.depth = DepthFormat::kF32;
  const compare::Report r = compare::CompareBuffers(raster, truth, scene, options);
  double sum_sq = 0.0, max_error = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double e = std::fabs(double(raster_depth[k]) - double(truth_depth[k]));
    sum_sq += e * e;
    max_error = std::fmax(max_error, e);
  }
  EXPECT_EQ(r.depth_samples, 3);
  EXPECT_DOUBLE_EQ(r.depth_error_max, max_error);
  EXPECT_DOUBLE_EQ(r.depth_error_rms, std::sqrt(sum_sq / 3.0));
  EXPECT_EQ(r.unexplained, 1);
}

TEST(Compare, ErrorImageShowsTheWorstClassPerPixel) {
  scene::Scene scene = CompareScene(3, 2);
  const SamplePattern pattern{{{0.25, 0.25}, {0.75, 0.75}}};
  VisibilityBuffer b = EmptyBuffer(scene, DepthFormat::kF32Reversed, pattern);
  compare::Report r;
  r.classes.assign(b.num_samples(), SampleClass::kAgree);
  // (0,0) empty agree; (1,0) agree with a hit; (2,0) edge + agree;
  // (0,1) edge + tie; (1,1) tie + unexplained; (2,1) unexplained + agree.
  b.mesh_id[b.Index(1, 0, 1)] = 0;
  r.classes[b.Index(2, 0, 0)] = SampleClass::kEdge;
  r.classes[b.Index(0, 1, 0)] = SampleClass::kEdge;
  r.classes[b.Index(0, 1, 1)] = SampleClass::kDepthTie;
  r.classes[b.Index(1, 1, 0)] = SampleClass::kUnexplained;
  r.classes[b.Index(1, 1, 1)] = SampleClass::kDepthTie;
  r.classes[b.Index(2, 1, 1)] = SampleClass::kUnexplained;
  const Image image = compare::ErrorImage(r, b);
  ASSERT_EQ(image.width, 3);
  ASSERT_EQ(image.height, 2);
  const glm::vec4 black(0, 0, 0, 1), grey(0.1f, 0.1f, 0.1f, 1), yellow(1, 1, 0, 1),
      blue(0, 0, 1, 1), red(1, 0, 0, 1);
  EXPECT_EQ(image.at(0, 0), black);
  EXPECT_EQ(image.at(1, 0), grey);
  EXPECT_EQ(image.at(2, 0), yellow);
  EXPECT_EQ(image.at(0, 1), blue);
  EXPECT_EQ(image.at(1, 1), red);
  EXPECT_EQ(image.at(2, 1), red);
  r.classes.pop_back();
  EXPECT_THROW(compare::ErrorImage(r, b), Error);
}

void ExpectCompareError(const VisibilityBuffer& raster, const VisibilityBuffer& truth,
                        const scene::Scene& scene, const RenderOptions& options,
                        const std::string& needle) {
  try {
    compare::CompareBuffers(raster, truth, scene, options);
    FAIL() << "no error, expected " << needle;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Compare, RejectsInconsistentInputs) {
  scene::Scene scene = CompareScene(8, 4);
  const std::uint32_t quad = AddScreenQuad(scene, {1, 3}, {7, 3}, {1, 1}, 2.0);
  const RenderOptions options;
  const VisibilityBuffer ok = EmptyBuffer(scene, options.depth);
  scene::Scene other_size = CompareScene(8, 5);
  ExpectCompareError(ok, EmptyBuffer(other_size, options.depth), scene, options,
                     "the raster buffer is 8x4x1 but the truth buffer is 8x5x1");
  ExpectCompareError(ok, EmptyBuffer(scene, options.depth, SamplePattern{{{0.25, 0.5}}}), scene,
                     options, "same pattern");
  ExpectCompareError(ok, ok, other_size, options, "but the scene is 8x5");
  ExpectCompareError(ok, EmptyBuffer(scene, DepthFormat::kU16), scene, options,
                     "depth formats differ");
  VisibilityBuffer bad = ok;
  SetHit(bad, 3, 7, 0);
  ExpectCompareError(bad, ok, scene, options, "raster sample 3 names mesh 7 but the scene has 1");
  SetHit(bad, 3, quad, 2);
  ExpectCompareError(ok, bad, scene, options, "truth sample 3 names triangle 2 of mesh 0");
  bad = ok;
  bad.depth.pop_back();
  ExpectCompareError(ok, bad, scene, options, "arrays do not match");
}

}  // namespace
}  // namespace tessera
