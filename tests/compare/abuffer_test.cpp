// The A-buffer comparison on hand-made fragment buffers: the truth's own
// layers written as fragments agree everywhere; a dropped coverage bit, a
// swapped pair or an extra surface is a difference classified by its first
// differing entry; approximated pixels are counted apart; the colour bound
// k/n·colour_max holds for exact images and catches a pixel beyond it.
#include <gtest/gtest.h>

#include <cmath>

#include "api/detail/lists.h"
#include "compare/compare.h"
#include "truth/scene_builders.h"
#include "truth/truth.h"

namespace tessera {
namespace {

using test::AddInstance;
using test::MakeMesh;
using test::ScreenToWorld;

scene::Mesh ScreenQuad(const scene::Scene& scene, glm::dvec4 rect, double w) {
  return MakeMesh(
      {ScreenToWorld(scene, {rect.x, rect.w}, w), ScreenToWorld(scene, {rect.z, rect.w}, w),
       ScreenToWorld(scene, {rect.z, rect.y}, w), ScreenToWorld(scene, {rect.x, rect.y}, w)},
      {0, 1, 2, 0, 2, 3});
}

// Three overlapping quads (transparent, transparent, opaque) on 40×30 px.
scene::Scene Quads() {
  scene::Scene s = test::MakeScene(40, 30, {0.0, 0.0, 2.0}, {0.0, 0.0, 0.0});
  const glm::dvec4 rects[] = {{3.25, 2.5, 30.75, 20.25}, {10.5, 8.25, 37.25, 27.5},
                              {6.75, 12.5, 24.5, 28.25}};
  const double depths[] = {2.0, 3.0, 4.5};
  const float opacity[] = {0.4f, 0.6f, 1.0f};
  for (int k = 0; k < 3; ++k) {
    AddInstance(s, ScreenQuad(s, rects[k], depths[k]));
    s.instances[k].material.color = glm::vec3(0.2f * k + 0.1f, 0.9f - 0.3f * k, 0.5f);
    s.instances[k].material.opacity = opacity[k];
  }
  return s;
}

// One surface of one sample's list.
struct Entry {
  std::uint32_t mesh;
  std::uint32_t prim;
  float depth;
};
using Lists = std::vector<std::vector<Entry>>;  // per sample, front to back

struct Case {
  scene::Scene scene = Quads();
  SamplePattern pattern = *SamplePattern::Standard(4);
  truth::LayerBuffer layers;
  Image image;  // the truth's composite
  Lists lists;  // the truth's layers, to be edited into an A-buffer
};

Case MakeCase() {
  Case c;
  Stats stats;
  truth::Tracer tracer(c.scene, RenderOptions{}, stats);
  tracer.TraceLayers(c.pattern, false, c.layers, stats);
  std::vector<glm::vec4> rgba;
  for (std::size_t j = 0; j < c.layers.num_layers(); ++j) {
    const scene::Material& m = c.scene.instances[c.layers.mesh_id[j]].material;
    rgba.emplace_back(m.color, m.opacity);
  }
  c.image = truth::CompositeLayers(c.layers, rgba);
  c.lists.resize(c.layers.num_samples());
  for (std::size_t i = 0; i < c.lists.size(); ++i) {
    for (std::uint32_t j = c.layers.first[i]; j < c.layers.first[i + 1]; ++j) {
      c.lists[i].push_back({c.layers.mesh_id[j], c.layers.prim_id[j], c.layers.depth[j]});
    }
  }
  return c;
}

std::size_t SampleIndex(const Case& c, int x, int y, int s) {
  return (static_cast<std::size_t>(y) * c.scene.width + x) * c.pattern.count() + s;
}

// Lists written as an A-buffer: one single-bit fragment per entry, a pixel's
// samples one after another so that each sample keeps its order.
FragmentBuffer AsFragments(const Case& c, const Lists& lists) {
  FragmentBuffer b;
  b.width = c.scene.width;
  b.height = c.scene.height;
  b.pattern = c.pattern;
  b.first.push_back(0);
  const int count = c.pattern.count();
  for (std::size_t p = 0; p < b.num_pixels(); ++p) {
    for (int s = 0; s < count; ++s) {
      for (const Entry& e : lists[p * count + s]) {
        Fragment f;
        f.depth = f.depth_far = e.depth;
        f.mesh_id = e.mesh;
        f.prim_id = e.prim;
        f.coverage = std::uint64_t{1} << s;
        f.alpha = c.scene.instances[e.mesh].material.opacity;
        b.fragments.push_back(f);
      }
    }
    b.first.push_back(static_cast<std::uint32_t>(b.fragments.size()));
  }
  b.approximated.assign(b.num_pixels(), 0);
  return b;
}

// The resolve of `lists` with material colours, written here independently:
// back to front, C = a·c + (1 - a)·C_behind, then the mean over samples.
Image Resolve(const Case& c, const Lists& lists) {
  Image image;
  image.width = c.scene.width;
  image.height = c.scene.height;
  const int count = c.pattern.count();
  for (std::size_t p = 0; p < lists.size() / count; ++p) {
    glm::dvec4 sum(0.0);
    for (int s = 0; s < count; ++s) {
      glm::dvec4 colour(0.0);
      const std::vector<Entry>& list = lists[p * count + s];
      for (auto e = list.rbegin(); e != list.rend(); ++e) {
        const scene::Material& m = c.scene.instances[e->mesh].material;
        const double a = m.opacity;
        colour = glm::dvec4(a * glm::dvec3(m.color) + (1.0 - a) * glm::dvec3(colour),
                            a + (1.0 - a) * colour.a);
      }
      sum += colour;
    }
    image.pixels.push_back(glm::vec4(sum / double(count)));
  }
  return image;
}

compare::ABufferReport CompareCase(const Case& c, const FragmentBuffer& b, const Image& image) {
  return compare::CompareABuffer(compare::ListsOfFragments(b), api::detail::ListsOfLayers(c.layers),
                                 {&image, &c.image, 1.0}, c.scene, RenderOptions{});
}

TEST(CompareABuffer, TruthAsFragmentsAgreesEverywhere) {
  const Case c = MakeCase();
  const compare::ABufferReport r = CompareCase(c, AsFragments(c, c.lists), Resolve(c, c.lists));
  EXPECT_EQ(r.coverage.samples, 40 * 30 * 4);
  EXPECT_EQ(r.coverage.agree, r.coverage.samples);
  EXPECT_EQ(r.pixels, 40 * 30);
  EXPECT_EQ(r.colour_bound_exceeded, 0);
  // Two independent composites of the same layers: only rounding apart.
  for (int k = 0; k < 4; ++k) EXPECT_LE(r.colour_error_max[k], compare::kColourEpsilon);
  EXPECT_LE(r.colour_bound_ratio_max, 1.0);
}

// Pixel (20, 15) lies inside all three quads, far from their edges.
TEST(CompareABuffer, DroppedOrSwappedLayerInsideIsUnexplained) {
  const Case c = MakeCase();
  const std::size_t i = SampleIndex(c, 20, 15, 1);
  ASSERT_EQ(c.lists[i].size(), 3u);
  for (int edit = 0; edit < 3; ++edit) {
    Lists lists = c.lists;
    if (edit == 0) lists[i].erase(lists[i].begin() + 1);                // the middle layer
    if (edit == 1) std::swap(lists[i][0], lists[i][1]);                 // wrong order
    if (edit == 2) lists[i].insert(lists[i].begin(), c.lists[i][1]);    // a surface twice
    const compare::ABufferReport r = CompareCase(c, AsFragments(c, lists), Resolve(c, lists));
    EXPECT_EQ(r.coverage.unexplained, 1) << edit;
    EXPECT_EQ(r.coverage.agree, r.coverage.samples - 1) << edit;
    EXPECT_EQ(r.coverage.classes[i], compare::SampleClass::kUnexplained) << edit;
    // One of four samples differs: the error is real and within a quarter.
    EXPECT_GT(r.colour_error_max.r + r.colour_error_max.g + r.colour_error_max.b, 1e-3) << edit;
    EXPECT_EQ(r.colour_bound_exceeded, 0) << edit;
  }
}

// A fourth quad whose left edge passes exactly through sample 0 (offset
// 0.375, 0.125) of pixel column 12: whether the truth sees it there or not,
// the A-buffer answering the other way is explained by the edge.
TEST(CompareABuffer, DifferenceOnAnEdgeIsEdge) {
  Case c;
  AddInstance(c.scene, ScreenQuad(c.scene, {12.375, 4.5, 20.0, 9.0}, 1.5));
  c.scene.instances[3].material.opacity = 0.5f;
  Stats stats;
  truth::Tracer tracer(c.scene, RenderOptions{}, stats);
  tracer.TraceLayers(c.pattern, false, c.layers, stats);
  c.lists.assign(c.layers.num_samples(), {});
  for (std::size_t k = 0; k < c.lists.size(); ++k) {
    for (std::uint32_t j = c.layers.first[k]; j < c.layers.first[k + 1]; ++j) {
      c.lists[k].push_back({c.layers.mesh_id[j], c.layers.prim_id[j], c.layers.depth[j]});
    }
  }
  c.image = Resolve(c, c.lists);
  const std::size_t i = SampleIndex(c, 12, 6, 0);
  Lists lists = c.lists;
  if (!lists[i].empty() && lists[i].front().mesh == 3) {
    lists[i].erase(lists[i].begin());
  } else {
    // Triangle 1 of the quad, (v0, v2, v3), holds its left edge.
    lists[i].insert(lists[i].begin(), Entry{3, 1, 0.0f});
  }
  const compare::ABufferReport r = CompareCase(c, AsFragments(c, lists), Resolve(c, lists));
  EXPECT_EQ(r.coverage.edge, 1);
  EXPECT_EQ(r.coverage.unexplained, 0);
  EXPECT_EQ(r.coverage.classes[i], compare::SampleClass::kEdge);
}

TEST(CompareABuffer, ApproximatedPixelsAreCountedApart) {
  const Case c = MakeCase();
  const std::size_t i = SampleIndex(c, 20, 15, 2);
  Lists lists = c.lists;
  lists[i].pop_back();
  FragmentBuffer b = AsFragments(c, lists);
  const std::size_t p = b.PixelIndex(20, 15);
  b.approximated[p] = 1;
  // The sample's deepest fragment left stands for the surface dropped
  // behind it (an overflow merge): only what lies in front of it is compared.
  std::uint32_t last = b.first[p + 1];
  for (std::uint32_t j = b.first[p]; j < b.first[p + 1]; ++j) {
    if (b.fragments[j].coverage >> 2 & 1) last = j;
  }
  ASSERT_LT(last, b.first[p + 1]);
  const compare::ABufferReport unmarked = CompareCase(c, b, Resolve(c, lists));
  EXPECT_EQ(unmarked.coverage.unexplained, 1);  // no merge: the flag alone excuses nothing
  b.fragments[last].merged = 1;
  const compare::ABufferReport r = CompareCase(c, b, Resolve(c, lists));
  EXPECT_EQ(r.coverage.unexplained, 0);
  EXPECT_EQ(r.coverage.agree, r.coverage.samples);
  EXPECT_EQ(r.approximated_pixels, 1);
  EXPECT_EQ(r.approximated_samples, 1);
  EXPECT_GT(r.approximated_colour_error_max.a + r.approximated_colour_error_max.r, 1e-3);
  for (int k = 0; k < 4; ++k) EXPECT_LE(r.colour_error_max[k], compare::kColourEpsilon);
}

TEST(CompareABuffer, ColourBeyondTheBoundIsCaught) {
  const Case c = MakeCase();
  Image image = Resolve(c, c.lists);
  image.at(5, 5).g += 0.01f;  // every sample agrees there: the bound is epsilon
  const compare::ABufferReport r = CompareCase(c, AsFragments(c, c.lists), image);
  EXPECT_EQ(r.colour_bound_exceeded, 1);
  EXPECT_NEAR(r.colour_error_max.g, 0.01, 1e-6);
  EXPECT_GT(r.colour_bound_ratio_max, 100.0);
}

TEST(CompareABuffer, MalformedInputsAreErrors) {
  const Case c = MakeCase();
  FragmentBuffer b = AsFragments(c, c.lists);
  const Image image = Resolve(c, c.lists);
  FragmentBuffer short_flags = b;
  short_flags.approximated.pop_back();
  EXPECT_THROW(compare::ListsOfFragments(short_flags), Error);
  FragmentBuffer bad_offsets = b;
  bad_offsets.first.back() += 1;
  EXPECT_THROW(compare::ListsOfFragments(bad_offsets), Error);
  FragmentBuffer bad_id = b;
  bad_id.fragments.front().prim_id = 7;
  EXPECT_THROW(CompareCase(c, bad_id, image), Error);
  compare::SurfaceLists other = compare::ListsOfFragments(b);
  other.pattern = *SamplePattern::Standard(4);
  std::swap(other.pattern.offsets[0], other.pattern.offsets[1]);
  EXPECT_THROW(compare::CompareABuffer(other, api::detail::ListsOfLayers(c.layers),
                                       {&image, &c.image, 1.0}, c.scene, RenderOptions{}),
               Error);
  Image small = image;
  small.pixels.pop_back();
  EXPECT_THROW(CompareCase(c, b, small), Error);
}

}  // namespace
}  // namespace tessera
