// The transparency truth against analytic scenes: layered quads give exactly
// the layers that cover each sample, in depth order, cut at the first opaque
// one, and composite to the colour computed here by hand; the answer does not
// depend on submission order or thread count; an opaque scene's first layer
// is the ordinary truth; a closed transparent sphere is crossed twice.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>

#include "truth/scene_builders.h"
#include "truth/truth.h"

namespace tessera {
namespace {

using test::AddInstance;
using test::MakeMesh;
using test::MakeScene;
using test::ScreenToWorld;

// A quad facing the camera at view depth w over screen rect (x0, y0, x1, y1).
scene::Mesh ScreenQuad(const scene::Scene& scene, glm::dvec4 rect, double w) {
  return MakeMesh(
      {ScreenToWorld(scene, {rect.x, rect.w}, w), ScreenToWorld(scene, {rect.z, rect.w}, w),
       ScreenToWorld(scene, {rect.z, rect.y}, w), ScreenToWorld(scene, {rect.x, rect.y}, w)},
      {0, 1, 2, 0, 2, 3});
}

struct Quad {
  glm::dvec4 rect;
  double w;
  glm::vec4 rgba;  // straight colour and opacity
};

truth::LayerBuffer TraceLayers(const scene::Scene& scene, const RenderOptions& options,
                               const SamplePattern& pattern, bool cull = false) {
  Stats stats;
  truth::Tracer tracer(scene, options, stats);
  truth::LayerBuffer out;
  tracer.TraceLayers(pattern, cull, out, stats);
  EXPECT_EQ(stats.counts["truth.layers"], static_cast<std::int64_t>(out.num_layers()));
  return out;
}

// Each layer's colour and opacity from its instance's material.
std::vector<glm::vec4> MaterialColours(const truth::LayerBuffer& layers,
                                       const scene::Scene& scene) {
  std::vector<glm::vec4> rgba;
  for (std::size_t j = 0; j < layers.num_layers(); ++j) {
    const scene::Material& m = scene.instances[layers.mesh_id[j]].material;
    rgba.emplace_back(m.color, m.opacity);
  }
  return rgba;
}

scene::Scene LayeredQuads(const std::vector<Quad>& quads) {
  scene::Scene scene = MakeScene(64, 48, {0.3, -0.2, 2.0}, {0.1, 0.0, -1.0});
  for (const Quad& q : quads) {
    const std::uint32_t id = AddInstance(scene, ScreenQuad(scene, q.rect, q.w));
    scene.instances[id].material.color = glm::vec3(q.rgba);
    scene.instances[id].material.opacity = q.rgba.a;
  }
  return scene;
}

const std::vector<Quad> kQuads = {
    {{4.25, 3.5, 40.75, 30.25}, 2.5, {0.9f, 0.1f, 0.2f, 0.25f}},
    {{20.5, 10.25, 60.25, 44.5}, 4.0, {0.1f, 0.8f, 0.3f, 0.5f}},
    {{12.75, 20.5, 50.5, 47.25}, 3.25, {0.2f, 0.3f, 0.9f, 0.75f}},
    {{30.25, 1.5, 62.5, 24.75}, 6.0, {0.7f, 0.7f, 0.1f, 1.0f}},   // opaque
    {{0.5, 0.5, 63.5, 47.5}, 9.0, {0.4f, 0.4f, 0.4f, 0.125f}},   // behind it all
};

bool Inside(const glm::dvec4& r, glm::dvec2 p) {
  return p.x > r.x && p.x < r.z && p.y > r.y && p.y < r.w;
}
double Margin(const glm::dvec4& r, glm::dvec2 p) {
  return std::fmin(std::fmin(std::fabs(p.x - r.x), std::fabs(p.x - r.z)),
                   std::fmin(std::fabs(p.y - r.y), std::fabs(p.y - r.w)));
}

// The quads covering point p, nearest first, cut after the first opaque one.
std::vector<std::uint32_t> ExpectedLayers(const std::vector<Quad>& quads, glm::dvec2 p) {
  std::vector<std::uint32_t> ids;
  for (std::uint32_t i = 0; i < quads.size(); ++i) {
    if (Inside(quads[i].rect, p)) ids.push_back(i);
  }
  std::sort(ids.begin(), ids.end(), [&](auto a, auto b) { return quads[a].w < quads[b].w; });
  const auto opaque = std::find_if(ids.begin(), ids.end(), [&](auto i) {
    return quads[i].rgba.a >= 1.0f;
  });
  if (opaque != ids.end()) ids.erase(opaque + 1, ids.end());
  return ids;
}

TEST(Truth, LayersAreTheCoveringSurfacesFrontToBackUpToTheFirstOpaque) {
  const scene::Scene scene = LayeredQuads(kQuads);
  const SamplePattern pattern = *SamplePattern::Standard(4);
  for (DepthFormat format : {DepthFormat::kF32Reversed, DepthFormat::kU24}) {
    RenderOptions options;
    options.depth = format;
    const truth::LayerBuffer layers = TraceLayers(scene, options, pattern);
    ASSERT_EQ(layers.num_samples(), std::size_t{64 * 48 * 4});
    EXPECT_EQ(layers.truncated_samples, 0);
    int deep = 0;
    for (int y = 0; y < scene.height; ++y) {
      for (int x = 0; x < scene.width; ++x) {
        for (int s = 0; s < pattern.count(); ++s) {
          const glm::dvec2 p = glm::dvec2(x, y) + pattern.offsets[s];
          const bool near_edge = std::any_of(kQuads.begin(), kQuads.end(), [&](const Quad& q) {
            return Margin(q.rect, p) < 1e-3;
          });
          if (near_edge) continue;
          const std::vector<std::uint32_t> expected = ExpectedLayers(kQuads, p);
          const std::size_t i = layers.Index(x, y, s);
          ASSERT_EQ(layers.first[i + 1] - layers.first[i], expected.size()) << x << "," << y;
          for (std::size_t k = 0; k < expected.size(); ++k) {
            const std::size_t j = layers.first[i] + k;
            EXPECT_EQ(layers.mesh_id[j], expected[k]);
            EXPECT_NEAR(layers.t[j], kQuads[expected[k]].w, 1e-5 * kQuads[expected[k]].w);
            const double d = WindowDepth(format, scene.camera.near, scene.camera.far,
                                         kQuads[expected[k]].w);
            EXPECT_NEAR(layers.depth[j], d, 8 * DepthResolution(format, d) + 1e-7);
          }
          deep += expected.size() >= 3 ? 1 : 0;
        }
      }
    }
    EXPECT_GT(deep, 100);  // the scene really stacks layers
  }
}

TEST(Truth, CompositeOfLayeredQuadsIsTheAnalyticOver) {
  const scene::Scene scene = LayeredQuads(kQuads);
  const SamplePattern pattern = *SamplePattern::Standard(8);
  const truth::LayerBuffer layers = TraceLayers(scene, RenderOptions{}, pattern);
  const Image image = truth::CompositeLayers(layers, MaterialColours(layers, scene));
  ASSERT_EQ(image.width, scene.width);
  int checked = 0;
  for (int y = 0; y < scene.height; ++y) {
    for (int x = 0; x < scene.width; ++x) {
      // The pixel's answer by hand: per sample, the expected quads composited
      // back to front (the reverse order of the implementation's recursion:
      // C = a·c + (1 - a)·C_behind), then the box filter.
      glm::dvec4 sum(0.0);
      bool clear = true;
      for (int s = 0; s < pattern.count(); ++s) {
        const glm::dvec2 p = glm::dvec2(x, y) + pattern.offsets[s];
        for (const Quad& q : kQuads) clear = clear && Margin(q.rect, p) >= 1e-3;
        const std::vector<std::uint32_t> ids = ExpectedLayers(kQuads, p);
        glm::dvec4 c(0.0);
        for (auto it = ids.rbegin(); it != ids.rend(); ++it) {
          const glm::dvec4 q(kQuads[*it].rgba);
          c = glm::dvec4(q.a * glm::dvec3(q) + (1.0 - q.a) * glm::dvec3(c),
                         q.a + (1.0 - q.a) * c.a);
        }
        sum += c;
      }
      if (!clear) continue;
      const glm::dvec4 expected = sum / double(pattern.count());
      for (int k = 0; k < 4; ++k) EXPECT_NEAR(image.at(x, y)[k], expected[k], 1e-6);
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
  // Fixed values: one sample under quads 0 and 2 (a = 0.25, 0.75) over the
  // opaque-free background quad 4 (a = 0.125).
  const glm::dvec2 p(14.0, 25.0);
  EXPECT_EQ(ExpectedLayers(kQuads, p), (std::vector<std::uint32_t>{0, 2, 4}));
}

// Shuffling instance order and triangle order within each mesh changes the
// ids but not the answer: every layer keeps its surface and depth, and the
// image is the same bytes.
TEST(Truth, LayersDoNotDependOnSubmissionOrderOrThreads) {
  const scene::Scene scene = LayeredQuads(kQuads);
  std::mt19937 rng(5);
  std::vector<std::uint32_t> order(kQuads.size());
  std::iota(order.begin(), order.end(), 0u);
  std::shuffle(order.begin(), order.end(), rng);
  scene::Scene shuffled = scene;
  for (std::size_t k = 0; k < order.size(); ++k) {
    shuffled.instances[k] = scene.instances[order[k]];
    scene::Mesh& mesh = shuffled.meshes[shuffled.instances[k].mesh];
    std::swap_ranges(mesh.indices.begin(), mesh.indices.begin() + 3, mesh.indices.begin() + 3);
  }
  const SamplePattern pattern = *SamplePattern::Standard(4);
  RenderOptions one_thread;
  one_thread.threads = 1;
  RenderOptions two_threads;
  two_threads.threads = 2;
  const truth::LayerBuffer a = TraceLayers(scene, one_thread, pattern);
  const truth::LayerBuffer b = TraceLayers(shuffled, two_threads, pattern);
  ASSERT_EQ(a.first, b.first);
  for (std::size_t j = 0; j < a.num_layers(); ++j) {
    ASSERT_EQ(a.mesh_id[j], order[b.mesh_id[j]]) << j;
    ASSERT_EQ(a.t[j], b.t[j]);
    // On the shared diagonal both triangles are hit at one t and the lower
    // id is kept, which renumbering changes; elsewhere the triangle stays.
    if (a.prim_id[j] != 1u - b.prim_id[j]) {
      ASSERT_LT(std::fabs(a.b1[j] - b.b1[j]) + std::fabs(a.b2[j] - b.b2[j]), 2.0f) << j;
    }
    ASSERT_EQ(a.depth[j], b.depth[j]);
  }
  const Image ia = truth::CompositeLayers(a, MaterialColours(a, scene));
  const Image ib = truth::CompositeLayers(b, MaterialColours(b, shuffled));
  ASSERT_EQ(ia.pixels.size(), ib.pixels.size());
  EXPECT_EQ(0, std::memcmp(ia.pixels.data(), ib.pixels.data(),
                           ia.pixels.size() * sizeof(glm::vec4)));
}

TEST(Truth, OpaqueSceneFirstLayerIsTheOrdinaryTruth) {
  scene::Scene scene = MakeScene(80, 60, {0.2, 0.5, 3.0}, {0.0, 0.0, 0.0});
  AddInstance(scene, test::UvSphere(24, 40, 0.8));
  AddInstance(scene, test::UvSphere(16, 24, 0.5),
              glm::dmat4(glm::dvec4(1, 0, 0, 0), glm::dvec4(0, 1, 0, 0), glm::dvec4(0, 0, 1, 0),
                         glm::dvec4(0.5, 0.2, 0.6, 1)));
  const SamplePattern pattern = *SamplePattern::Standard(4);
  for (bool cull : {false, true}) {
    Stats stats;
    truth::Tracer tracer(scene, RenderOptions{}, stats);
    VisibilityBuffer single;
    tracer.Trace(pattern, cull, single, stats);
    truth::LayerBuffer layers;
    tracer.TraceLayers(pattern, cull, layers, stats);
    ASSERT_EQ(layers.num_samples(), single.num_samples());
    int hits = 0;
    for (std::size_t i = 0; i < single.num_samples(); ++i) {
      const std::uint32_t n = layers.first[i + 1] - layers.first[i];
      ASSERT_LE(n, 1u);
      ASSERT_EQ(n == 1, single.mesh_id[i] != kNoHit) << i;
      if (n == 0) continue;
      const std::uint32_t j = layers.first[i];
      // Trace keeps whichever of two equally distant triangles Embree met
      // first, the layers the lower id: they may differ only at an exact tie.
      if (layers.mesh_id[j] != single.mesh_id[i] || layers.prim_id[j] != single.prim_id[i]) {
        EXPECT_EQ(layers.depth[j], single.depth[i]) << i;
      } else {
        EXPECT_EQ(layers.depth[j], single.depth[i]) << i;
        EXPECT_EQ(layers.b1[j], single.b1[i]) << i;
        EXPECT_EQ(layers.b2[j], single.b2[i]) << i;
      }
      ++hits;
    }
    EXPECT_GT(hits, 1000);
  }
}

TEST(Truth, TransparentClosedSphereIsCrossedTwiceUnlessBackfacesAreCulled) {
  scene::Scene scene = MakeScene(72, 54, {0.0, 0.0, 3.0}, {0.0, 0.0, 0.0});
  AddInstance(scene, test::UvSphere(24, 48, 1.0));
  scene.instances[0].material.opacity = 0.5f;
  const SamplePattern pattern = SamplePattern::Center();
  const truth::LayerBuffer all = TraceLayers(scene, RenderOptions{}, pattern);
  const truth::LayerBuffer culled = TraceLayers(scene, RenderOptions{}, pattern, true);
  // The silhouette of a unit sphere seen from 3: half-angle asin(1/3); a
  // pixel centre well inside it (ray angle below 0.9 of that) meets the
  // faceted sphere twice.
  const test::CameraBasis basis = test::Basis(scene);
  int inside = 0;
  for (int y = 0; y < scene.height; ++y) {
    for (int x = 0; x < scene.width; ++x) {
      const glm::dvec3 p = ScreenToWorld(scene, {x + 0.5, y + 0.5}, 1.0) - basis.eye;
      const double angle = std::acos(glm::dot(glm::normalize(p), basis.forward));
      const std::size_t i = all.Index(x, y, 0);
      const std::uint32_t n = all.first[i + 1] - all.first[i];
      const std::uint32_t m = culled.first[i + 1] - culled.first[i];
      if (angle < 0.9 * std::asin(1.0 / 3.0)) {
        ASSERT_EQ(n, 2u) << x << "," << y;
        ASSERT_EQ(m, 1u) << x << "," << y;
        const std::uint32_t j = all.first[i];
        EXPECT_LT(all.t[j], all.t[j + 1]);
        EXPECT_EQ(all.prim_id[j], culled.prim_id[culled.first[i]]);  // the front face
        ++inside;
      } else if (angle > 1.1 * std::asin(1.0 / 3.0)) {
        ASSERT_EQ(n, 0u);
      }
    }
  }
  EXPECT_GT(inside, 200);
}

// A transparent quad far larger than its distance is split into pieces by the
// truth (docs/verification.md); pieces sharing edges must not double it.
TEST(Truth, SplitTransparentQuadIsOneLayer) {
  scene::Scene scene = MakeScene(48, 32, {0.0, 0.0, 0.0}, {0.0, 0.0, -1.0});
  const double big = 1e5;
  AddInstance(scene, MakeMesh({{-big, -big, -3.0}, {big, -big, -3.0}, {big, big, -3.0},
                               {-big, big, -3.0}},
                              {0, 1, 2, 0, 2, 3}));
  scene.instances[0].material.opacity = 0.3f;
  const truth::LayerBuffer layers =
      TraceLayers(scene, RenderOptions{}, *SamplePattern::Standard(16));
  for (std::size_t i = 0; i < layers.num_samples(); ++i) {
    ASSERT_EQ(layers.first[i + 1] - layers.first[i], 1u) << i;
    EXPECT_NEAR(layers.t[layers.first[i]], 3.0, 1e-5);
  }
}

// Two triangles of one mesh that cross each other, 10^-6 apart in depth or
// less (the folds of a scan, crossing triangles of a soup), sharing no
// corner or only their apex: two surfaces, so every ray inside both meets
// two layers, however close their hits (the shared-corner rule must not
// merge them away from the corner).
TEST(Truth, CrossingTrianglesOfOneMeshAreTwoLayers) {
  for (const bool shared_apex : {false, true}) {
    SCOPED_TRACE(shared_apex ? "sharing the apex" : "sharing no corner");
    scene::Scene scene = MakeScene(48, 32, {0.0, 0.0, 0.0}, {0.0, 0.0, -1.0});
    AddInstance(scene, MakeMesh({{-2.0, -2.0, -3.0},
                                 {2.0, -2.0, -3.0},
                                 {0.0, 2.0, -3.0},
                                 {-2.0, -1.8, -3.0 + 1e-6},
                                 {2.0, -1.8, -3.0 - 1e-6},
                                 {0.0, 1.9, -3.0}},
                                {0, 1, 2, 3, 4, shared_apex ? 2u : 5u}));
    scene.instances[0].material.opacity = 0.5f;
    const truth::LayerBuffer layers = TraceLayers(scene, RenderOptions{}, SamplePattern::Center());
    int both = 0;
    for (int y = 0; y < scene.height; ++y) {
      for (int x = 0; x < scene.width; ++x) {
        // Where the ray meets the triangles' distance: |x| <= 0.5 and
        // -1.5 <= y <= 0.3 lies inside both (at y = 0.3 they reach |x| <
        // 0.85, at y = -1.5 beyond 1.7), 0.35 or more from any edge.
        const glm::dvec3 p = ScreenToWorld(scene, {x + 0.5, y + 0.5}, 3.0);
        if (std::fabs(p.x) > 0.5 || p.y < -1.5 || p.y > 0.3) continue;
        const std::size_t i = layers.Index(x, y, 0);
        ASSERT_EQ(layers.first[i + 1] - layers.first[i], 2u) << x << "," << y;
        const std::uint32_t j = layers.first[i];
        EXPECT_NE(layers.prim_id[j], layers.prim_id[j + 1]);
        EXPECT_LT(std::fabs(layers.t[j] - layers.t[j + 1]), 1e-5f * layers.t[j]);
        ++both;
      }
    }
    EXPECT_GT(both, 200);
  }
}

TEST(Truth, CompositeRejectsAColourCountThatIsNotTheLayerCount) {
  const scene::Scene scene = LayeredQuads(kQuads);
  const truth::LayerBuffer layers = TraceLayers(scene, RenderOptions{}, SamplePattern::Center());
  std::vector<glm::vec4> rgba = MaterialColours(layers, scene);
  rgba.pop_back();
  EXPECT_THROW(truth::CompositeLayers(layers, rgba), Error);
}

}  // namespace
}  // namespace tessera
