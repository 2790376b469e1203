// Raster against Embree through the public entry points: on the canonical
// scenes (reduced in size) and on random scenes, for every depth format and
// sub-pixel precision, no sample is unexplained; results do not depend on the
// thread count; two renderers in one process do not interfere.
#include <random>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "api/api.h"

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

std::string Describe(const RenderOptions& o) {
  return std::string(ToString(o.depth)) + " bits=" + std::to_string(o.subpixel_bits) +
         " cull=" + CullToString(o.cull);
}

void ExpectExplained(const scene::Scene& s, const RenderOptions& o, const std::string& what) {
  const api::Verification v = api::Verify(s, o);
  EXPECT_EQ(v.report.unexplained, 0) << what << " " << Describe(o) << ": edge " << v.report.edge
                                     << ", depth_tie " << v.report.depth_tie;
  EXPECT_EQ(v.report.agree + v.report.edge + v.report.depth_tie + v.report.unexplained,
            v.report.samples);
  // The classes must stay rare: a class that explained most samples would
  // explain nothing.
  EXPECT_LT(v.report.edge + v.report.depth_tie, v.report.samples / 20) << what;
}

TEST(Api, CanonicalScenesHaveNoUnexplainedSamples) {
  for (const char* name : {"demo", "cube", "sphere_100k", "terrain_2m"}) {
    const scene::Scene s = LoadCanonical(name, 320, 180);
    for (DepthFormat depth : {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU24,
                              DepthFormat::kU16}) {
      RenderOptions o;
      o.depth = depth;
      ExpectExplained(s, o, name);
    }
  }
}

TEST(Api, SubpixelPrecisionsAndBackfaceCullingStayExplained) {
  const scene::Scene s = LoadCanonical("demo", 256, 144);
  for (int bits : {4, 8, 12}) {
    for (std::uint32_t cull : {std::uint32_t{kCullNone}, kCullFrustum | kCullBackface}) {
      RenderOptions o;
      o.subpixel_bits = bits;
      o.cull = cull;
      ExpectExplained(s, o, "demo");
    }
  }
}

/// Random triangles of random sizes around the origin, some crossing the near
/// plane or leaving the frustum, split over a few meshes.
scene::Scene RandomScene(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> pos(-1.5f, 1.5f);
  std::uniform_real_distribution<float> size(0.01f, 1.0f);
  scene::Scene s;
  s.width = 200;
  s.height = 120;
  for (int m = 0; m < 3; ++m) {
    scene::Mesh mesh;
    for (int t = 0; t < 150; ++t) {
      const float cx = pos(rng), cy = pos(rng), cz = pos(rng) * 1.5f, r = size(rng);
      for (int k = 0; k < 3; ++k) {
        mesh.x.push_back(cx + r * pos(rng));
        mesh.y.push_back(cy + r * pos(rng));
        mesh.z.push_back(cz + r * pos(rng));
        mesh.indices.push_back(static_cast<std::uint32_t>(mesh.x.size() - 1));
      }
    }
    s.meshes.push_back(std::move(mesh));
    s.instances.push_back(scene::Instance{static_cast<std::uint32_t>(m), glm::dmat4(1.0), {}});
  }
  return s;
}

TEST(Api, RandomScenesHaveNoUnexplainedSamples) {
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const scene::Scene s = RandomScene(seed);
    for (DepthFormat depth : {DepthFormat::kF32Reversed, DepthFormat::kU16}) {
      RenderOptions o;
      o.depth = depth;
      o.cull = seed % 2 ? kCullNone : (kCullFrustum | kCullBackface);
      ExpectExplained(s, o, "seed " + std::to_string(seed));
    }
  }
}

void ExpectSameVisibility(const VisibilityBuffer& a, const VisibilityBuffer& b) {
  EXPECT_EQ(a.depth, b.depth);
  EXPECT_EQ(a.mesh_id, b.mesh_id);
  EXPECT_EQ(a.prim_id, b.prim_id);
}

TEST(Api, ResultsDoNotDependOnThreadsOrTileSize) {
  const scene::Scene s = LoadCanonical("demo", 240, 135);
  RenderOptions one;
  one.threads = 1;
  const api::Frame raster1 = api::Renderer(one).Render(s);
  const api::Frame truth1 = api::Truth(s, one, false);
  for (int threads : {2, 7}) {
    for (int tile : {32, 128}) {
      RenderOptions o;
      o.threads = threads;
      o.tile_px = tile;
      ExpectSameVisibility(api::Renderer(o).Render(s).visibility, raster1.visibility);
      ExpectSameVisibility(api::Truth(s, o, false).visibility, truth1.visibility);
    }
  }
}

TEST(Api, TwoRenderersInOneProcessAreIndependent) {
  const scene::Scene s = LoadCanonical("demo", 160, 90);
  RenderOptions reversed, u16;
  u16.depth = DepthFormat::kU16;
  const api::Renderer a(reversed), b(u16);
  const api::Frame fa1 = a.Render(s);
  const api::Frame fb = b.Render(s);
  const api::Frame fa2 = a.Render(s);
  ExpectSameVisibility(fa1.visibility, fa2.visibility);
  EXPECT_NE(fa1.visibility.depth, fb.visibility.depth);
}

TEST(Api, RenderingIntoAReusedFrameEqualsAFreshFrame) {
  // One renderer, one Frame, scenes of different sizes in a row (bigger,
  // smaller, bigger): the kept frame memory and the reused buffers give the
  // frame a fresh renderer gives.
  const std::vector<scene::Scene> scenes = {
      LoadCanonical("demo", 240, 135), LoadCanonical("cube", 96, 64),
      LoadCanonical("sphere_100k", 200, 150), LoadCanonical("demo", 64, 36)};
  RenderOptions o;
  o.threads = 2;
  o.samples = 4;
  const api::Renderer renderer(o);
  api::Frame frame;
  for (const scene::Scene& s : scenes) {
    renderer.Render(s, frame);
    const api::Frame fresh = api::Renderer(o).Render(s);
    ExpectSameVisibility(frame.visibility, fresh.visibility);
    EXPECT_EQ(frame.visibility.width, s.width);
    EXPECT_EQ(frame.stats.counts.at("samples.written"), fresh.stats.counts.at("samples.written"));
    EXPECT_EQ(frame.stats.info.at("engine"), "tiled");
  }
  // The same Frame into an A-buffer renderer: no stale samples, lists set.
  RenderOptions a = o;
  a.method = Method::kABuffer;
  api::Renderer(a).Render(scenes[1], frame);
  EXPECT_TRUE(frame.fragments.has_value());
  EXPECT_EQ(frame.visibility.num_samples(), 0u);
  EXPECT_EQ(frame.visibility.width, scenes[1].width);
  renderer.Render(scenes[0], frame);
  EXPECT_FALSE(frame.fragments.has_value());
  ExpectSameVisibility(frame.visibility, api::Renderer(o).Render(scenes[0]).visibility);
}

TEST(Api, OneRendererCalledFromTwoThreadsAtOnce) {
  // Concurrent calls share the renderer: one uses the kept frame memory, the
  // other its own; both frames are the single-threaded frame.
  const scene::Scene s = LoadCanonical("sphere_100k", 160, 120);
  const scene::Scene t = LoadCanonical("demo", 200, 100);
  RenderOptions o;
  o.threads = 1;
  const api::Renderer renderer(o);
  const api::Frame expected_s = api::Renderer(o).Render(s);
  const api::Frame expected_t = api::Renderer(o).Render(t);
  for (int round = 0; round < 3; ++round) {
    api::Frame fs, ft;
    std::thread other([&] { renderer.Render(s, fs); });
    renderer.Render(t, ft);
    other.join();
    ExpectSameVisibility(fs.visibility, expected_s.visibility);
    ExpectSameVisibility(ft.visibility, expected_t.visibility);
  }
  const api::Renderer copy = renderer;  // options copied, frame memory its own
  ExpectSameVisibility(copy.Render(t).visibility, expected_t.visibility);
}

}  // namespace
}  // namespace tessera
