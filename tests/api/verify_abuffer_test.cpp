// The A-buffer against the transparency truth through api::Verify: on nested
// transparent shells no coverage difference is unexplained and every pixel's colour is within k/n·colour_max of the
// truth's, k of its n samples differing (docs/verification.md derives it);
// an opaque one-sample frame agrees with the z-buffer's verification; an
// overflowing pixel is reported as approximated, never as a bug.
#include <gtest/gtest.h>

#include "api/api.h"
#include "api/detail/lists.h"
#include "compare/compare.h"
#include "truth/truth.h"

namespace tessera {
namespace {

scene::Scene LoadCanonical(const std::string& name, int width, int height) {
  Stats stats;
  scene::Scene s = scene::LoadScene(std::string(TESSERA_SOURCE_DIR) + "/scenes/" + name + ".json",
                                    scene::LoadOptions{}, stats);
  s.width = width;
  s.height = height;
  return s;
}

RenderOptions ABuffer(int samples) {
  RenderOptions o;
  o.method = Method::kABuffer;
  o.samples = samples;
  return o;
}

void ExpectWithinBounds(const api::Verification& v, const std::string& what) {
  ASSERT_TRUE(v.abuffer.has_value()) << what;
  const compare::ABufferReport& r = v.abuffer->report;
  const compare::Report& c = r.coverage;
  EXPECT_EQ(c.unexplained, 0) << what << ": edge " << c.edge << ", depth_tie " << c.depth_tie;
  EXPECT_EQ(c.agree + c.edge + c.depth_tie + c.unexplained, c.samples) << what;
  EXPECT_LT(c.edge + c.depth_tie, c.samples / 20) << what;
  EXPECT_TRUE(v.abuffer->colour_bound_applies) << what;
  EXPECT_EQ(r.colour_bound_exceeded, 0)
      << what << ": ratio " << r.colour_bound_ratio_max << ", max error " << r.colour_error_max.r
      << " " << r.colour_error_max.g << " " << r.colour_error_max.b << " " << r.colour_error_max.a;
  EXPECT_EQ(r.approximated_pixels, 0) << what;
  // The report is the coverage report that the CLI prints and gates on.
  EXPECT_EQ(v.report.unexplained, c.unexplained);
  EXPECT_EQ(v.report.samples, c.samples);
}

// glass in miniature: an opaque sphere inside three transparent shells
// (opacity 0.3), coarse enough that no pixel overflows the budget.
scene::Scene MiniGlass() {
  scene::Scene s = LoadCanonical("cube", 96, 54);
  s.meshes = {scene::Generate({"sphere", 2000, 1})};
  s.instances.clear();
  for (int k = 0; k < 4; ++k) {
    scene::Instance instance;
    instance.model = glm::dmat4(1.0 + 0.2 * k);
    instance.model[3][3] = 1.0;
    instance.material.color = k == 0 ? glm::vec3(0.9f, 0.6f, 0.3f) : glm::vec3(0.5f, 0.7f, 0.9f);
    instance.material.opacity = k == 0 ? 1.0f : 0.3f;
    s.instances.push_back(instance);
  }
  return s;
}

TEST(Api, LayeredShellsABufferMatchesTheTransparencyTruth) {
  const scene::Scene s = MiniGlass();
  for (int samples : {8, 16}) {
    RenderOptions o = ABuffer(samples);
    o.abuffer_budget = 64;
    const api::Verification v = api::Verify(s, o);
    ExpectWithinBounds(v, "shells x" + std::to_string(samples));
    // The scene is layered: the truth sees through several surfaces per sample.
    EXPECT_GT(v.truth.stats.counts.at("truth.layers"), 3 * v.report.samples / 2);
    EXPECT_GT(v.abuffer->report.colour_error_max.r, 0.0);  // edges do differ
  }
}

// Opaque and one sample per pixel: the A-buffer's front fragment per sample
// is what the z-buffer stores, so both verifications classify alike.
TEST(Api, OpaqueOneSampleABufferVerifiesLikeTheZBuffer) {
  const scene::Scene s = LoadCanonical("cube", 128, 72);
  const api::Verification a = api::Verify(s, ABuffer(1));
  ExpectWithinBounds(a, "cube x1");
  RenderOptions z;
  const api::Verification b = api::Verify(s, z);
  EXPECT_EQ(a.raster.visibility.mesh_id, b.raster.visibility.mesh_id);
  EXPECT_EQ(a.raster.visibility.prim_id, b.raster.visibility.prim_id);
  EXPECT_EQ(a.report.edge, b.report.edge);
  EXPECT_EQ(a.report.unexplained, b.report.unexplained);
}

// Many transparent layers over few pixels and a budget of 2 fragments per
// pixel: merged pixels are counted as approximated and kept out of the
// classes; their colour error is reported on its own.
TEST(Api, OverflowingPixelsAreReportedAsApproximated) {
  const scene::Scene s = MiniGlass();
  RenderOptions o = ABuffer(8);
  o.abuffer_budget = 2;
  const api::Verification v = api::Verify(s, o);
  ASSERT_TRUE(v.abuffer.has_value());
  const compare::ABufferReport& r = v.abuffer->report;
  EXPECT_GT(r.approximated_pixels, 0);
  EXPECT_EQ(r.coverage.unexplained, 0);
  EXPECT_EQ(r.colour_bound_exceeded, 0);
  const nlohmann::json j = api::ReportJson(v, s, o);
  EXPECT_EQ(j.at("abuffer").at("approximated_pixels").get<std::int64_t>(), r.approximated_pixels);
}

// The bound on approximated pixels is a check, not a pass: with the first
// fragment of every approximated pixel that is not itself a merge renamed
// to a triangle of the far side of its shell, their samples become
// unexplained.
TEST(Api, ApproximatedPixelsAreCheckedInFrontOfTheirMerge) {
  const scene::Scene s = MiniGlass();
  RenderOptions o = ABuffer(8);
  o.abuffer_budget = 2;
  const api::Verification v = api::Verify(s, o);
  ASSERT_TRUE(v.abuffer.has_value() && v.raster.fragments.has_value());
  FragmentBuffer bad = *v.raster.fragments;
  int renamed = 0;
  for (std::size_t p = 0; p < bad.num_pixels(); ++p) {
    if (!bad.approximated[p] || bad.first[p] == bad.first[p + 1]) continue;
    Fragment& f = bad.fragments[bad.first[p]];
    if (f.merged) continue;
    f.prim_id = (f.prim_id + s.meshes[0].num_triangles() / 2) % s.meshes[0].num_triangles();
    ++renamed;
  }
  ASSERT_GT(renamed, 10);
  Stats stats;
  truth::Tracer tracer(s, o, stats);
  truth::LayerBuffer layers;
  tracer.TraceLayers(api::PatternOf(o), false, layers, stats);
  const compare::SurfaceLists truth_lists = api::detail::ListsOfLayers(layers);
  const compare::ResolvedPair images{&v.abuffer->abuffer_image, &v.abuffer->truth_image,
                                     v.abuffer->colour_max};
  const compare::ABufferReport good = compare::CompareABuffer(
      compare::ListsOfFragments(*v.raster.fragments), truth_lists, images, s, o);
  EXPECT_EQ(good.coverage.unexplained, 0);
  const compare::ABufferReport r =
      compare::CompareABuffer(compare::ListsOfFragments(bad), truth_lists, images, s, o);
  EXPECT_GT(r.coverage.unexplained, renamed);
}

TEST(Api, ABufferVerifyRejectsOtherMethods) {
  const scene::Scene s = LoadCanonical("cube", 32, 18);
  EXPECT_THROW(api::VerifyABuffer(s, RenderOptions{}, shade::Shading::kFlat), Error);
}

}  // namespace
}  // namespace tessera
