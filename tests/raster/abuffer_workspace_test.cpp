// The A-buffer's kept frame memory (ABufferWorkspace): one workspace and one
// fragment buffer reused frame after frame, across every kind of change
// between frames (image size up and down, sample count, budget with and
// without overflow, depth format, tile size, threads, opaque-only and empty
// scenes, frames that failed), must give exactly the lists, opaque samples
// and counters of a fresh render each time.
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "raster/raster.h"
#include "raster/test_abuffer.h"
#include "raster/test_oracle.h"

namespace tessera::raster {
namespace {

using testing::ErrorOf;
using testing::RandomScene;

// One frame of a sequence: a scene with its options and pattern, and
// whether it asks for the opaque samples too.
struct Step {
  scene::Scene scene;
  RenderOptions options;
  SamplePattern pattern;
  bool opaque = false;
};

Step MakeStep(scene::Scene s, int samples) {
  Step step;
  step.scene = std::move(s);
  step.options.method = Method::kABuffer;
  step.options.samples = samples;
  step.pattern = *SamplePattern::Standard(samples);
  return step;
}

void ExpectSameFrame(const FragmentBuffer& fresh, const FragmentBuffer& kept,
                     const Stats& fresh_stats, const Stats& kept_stats) {
  EXPECT_EQ(kept.width, fresh.width);
  EXPECT_EQ(kept.height, fresh.height);
  EXPECT_EQ(kept.pattern.offsets, fresh.pattern.offsets);
  EXPECT_EQ(kept.depth_format, fresh.depth_format);
  testing::ExpectSameLists(fresh, kept, "kept workspace");
  EXPECT_EQ(kept_stats.counts, fresh_stats.counts);
  EXPECT_EQ(kept_stats.info, fresh_stats.info);
}

// Renders `step` into the reused `kept` buffers with `workspace` and
// compares it with a render into fresh buffers and a fresh workspace; a
// step that fails must fail with the fresh render's message.
void ExpectStepMatches(const Step& step, ABufferWorkspace& workspace, FragmentBuffer& kept,
                       VisibilityBuffer& kept_opaque) {
  FragmentBuffer fresh;
  VisibilityBuffer fresh_opaque;
  Stats fresh_stats, kept_stats;
  const ABufferTargets fresh_targets{&fresh, step.opaque ? &fresh_opaque : nullptr};
  const ABufferTargets kept_targets{&kept, step.opaque ? &kept_opaque : nullptr};
  const std::string fresh_error = ErrorOf([&] {
    RasterizeABuffer(step.scene, step.options, step.pattern, fresh_targets, fresh_stats);
  });
  const std::string kept_error = ErrorOf([&] {
    RasterizeABuffer(step.scene, step.options, step.pattern, kept_targets, kept_stats, workspace);
  });
  ASSERT_EQ(kept_error, fresh_error);
  if (fresh_error != "no error") return;
  ExpectSameFrame(fresh, kept, fresh_stats, kept_stats);
  if (step.opaque) testing::ExpectSameVisibility(fresh_opaque, kept_opaque);
}

// `s` with a non-finite vertex in its last instance's last triangle: setup
// of the last chunk fails after the earlier ones have filled the workspace.
scene::Scene WithNanVertex(scene::Scene s) {
  scene::Mesh mesh = s.meshes[s.instances.back().mesh];
  mesh.x.back() = std::numeric_limits<float>::quiet_NaN();
  testing::AddInstance(s, mesh, glm::dmat4(1.0));
  return s;
}

TEST(ABufferWorkspace, ReusedAcrossChangingFramesMatchesFreshFrames) {
  std::vector<Step> steps;
  {
    // More than one setup chunk (32768 triangles), transparent layers.
    Step big = MakeStep(RandomScene(1, 40000, 160, 100, 4), 16);
    big.options.threads = 2;
    big.opaque = true;
    steps.push_back(big);
  }
  {
    Step small = MakeStep(RandomScene(2, 600, 72, 40, 3), 1);
    small.options.depth = DepthFormat::kU16;
    small.options.tile_px = 16;
    small.options.threads = 1;
    steps.push_back(small);  // smaller image, one sample, another format and tile size
  }
  {
    Step overflow = MakeStep(RandomScene(3, 3000, 120, 90, 6), 4);
    overflow.options.abuffer_budget = 2;  // overflows: merges counted
    overflow.options.depth = DepthFormat::kF32;
    overflow.options.tile_px = 40;
    overflow.options.threads = 3;
    steps.push_back(overflow);
  }
  {
    scene::Scene opaque_only = RandomScene(4, 2000, 130, 70, 2);
    opaque_only.instances.pop_back();
    Step opaque = MakeStep(opaque_only, 8);
    opaque.options.tile_px = 128;
    opaque.opaque = true;
    steps.push_back(opaque);
  }
  {
    Step failed = MakeStep(WithNanVertex(RandomScene(5, 40000, 150, 90, 2)), 16);
    failed.options.threads = 2;
    steps.push_back(failed);  // fails in setup, after a fuller workspace than before
  }
  {
    Step bad_opacity = MakeStep(RandomScene(6, 500, 64, 64, 2), 4);
    bad_opacity.scene.instances.back().material.opacity = 1.5f;
    steps.push_back(bad_opacity);  // fails before setup
  }
  steps.push_back(MakeStep(testing::MakeScene(50, 30, testing::Camera90()), 64));  // no triangles
  {
    Step wide = MakeStep(RandomScene(7, 4000, 210, 60, 5), 64);
    wide.options.abuffer_budget = 8;
    wide.options.depth = DepthFormat::kU24;
    wide.options.tile_px = 24;
    steps.push_back(wide);
  }
  steps.push_back(steps[0]);  // back to the first: bigger again
  ABufferWorkspace workspace;
  FragmentBuffer kept;
  VisibilityBuffer kept_opaque;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    SCOPED_TRACE("frame " + std::to_string(i));
    ExpectStepMatches(steps[i], workspace, kept, kept_opaque);
  }
  EXPECT_GT(workspace.bytes(), 0u);
}

TEST(ABufferWorkspace, SecondFrameAllocatesNoMoreMemory) {
  // The same frame twice through one workspace and buffer: the workspace
  // keeps what it had and the buffer's arrays are reused, not reallocated.
  // One thread: then the same thread slot runs every tile of both frames;
  // with more, which slot's scratch and arenas a tile grows depends on the
  // scheduling, so a slot idle in the first frame may grow in the second.
  Step step = MakeStep(RandomScene(8, 5000, 140, 80, 4), 16);
  step.options.threads = 1;
  ABufferWorkspace workspace;
  FragmentBuffer buffer;
  Stats first_stats;
  RasterizeABuffer(step.scene, step.options, step.pattern, {&buffer, nullptr}, first_stats,
                   workspace);
  const std::size_t bytes = workspace.bytes();
  const Fragment* fragments = buffer.fragments.data();
  const std::uint32_t* first = buffer.first.data();
  Stats second_stats;
  RasterizeABuffer(step.scene, step.options, step.pattern, {&buffer, nullptr}, second_stats,
                   workspace);
  EXPECT_EQ(workspace.bytes(), bytes);
  EXPECT_EQ(buffer.fragments.data(), fragments);
  EXPECT_EQ(buffer.first.data(), first);
  EXPECT_EQ(second_stats.counts, first_stats.counts);
}

}  // namespace
}  // namespace tessera::raster
