// The tiled engine against the reference on full canonical workloads at
// 1920x1080: every sample bit-identical, every counter equal, with the
// widest SIMD target and two threads.
#include <bit>
#include <string>

#include <gtest/gtest.h>

#include "raster/raster.h"
#include "scene/scene.h"

namespace tessera::raster {
namespace {

TEST(RasterTiledSlow, CanonicalWorkloadsMatchTheReferenceAt1080p) {
  for (const char* name : {"soup_1m", "sphere_1m"}) {
    scene::Scene s;  // canonical camera and resolution
    s.meshes.push_back(scene::GenerateWorkload(name));
    s.instances.push_back(scene::Instance{});
    RenderOptions options;
    options.cull = kCullFrustum | kCullBackface;
    options.threads = 2;
    VisibilityBuffer reference, tiled;
    Stats reference_stats, tiled_stats;
    RasterizeReference(s, options, SamplePattern::Center(), reference, reference_stats);
    RasterizeTiled(s, options, SamplePattern::Center(), tiled, tiled_stats);
    SCOPED_TRACE(name);
    ASSERT_EQ(reference.num_samples(), tiled.num_samples());
    std::size_t differing = 0;
    for (std::size_t i = 0; i < reference.num_samples(); ++i) {
      differing += reference.prim_id[i] != tiled.prim_id[i] ||
                   reference.mesh_id[i] != tiled.mesh_id[i] ||
                   std::bit_cast<std::uint32_t>(reference.depth[i]) !=
                       std::bit_cast<std::uint32_t>(tiled.depth[i]);
    }
    EXPECT_EQ(differing, 0u);
    for (const auto& [key, value] : reference_stats.counts) {
      EXPECT_EQ(tiled_stats.counts[key], value) << key;
    }
    EXPECT_GT(reference_stats.counts["samples.written"], 100000);
  }
}

}  // namespace
}  // namespace tessera::raster
