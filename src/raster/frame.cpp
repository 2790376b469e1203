// Per-frame validation and counters shared by the reference and the tiled
// engine (detail/frame.h): one place decides what input is acceptable.
#include <cmath>
#include <new>
#include <string>

#include "raster/detail/fixed.h"
#include "raster/detail/frame.h"
#include "raster/detail/vertex.h"

namespace tessera::raster::detail {

namespace {

void ValidatePattern(const SamplePattern& pattern, const std::string& where) {
  if (pattern.offsets.empty()) Fail(where, "the sample pattern has no samples");
  for (std::size_t s = 0; s < pattern.offsets.size(); ++s) {
    for (double o : {pattern.offsets[s].x, pattern.offsets[s].y}) {
      // Offsets on the 1/16 grid are exact on every sub-pixel grid (bits >= 4).
      if (!(o >= 0.0 && o < 1.0) || std::floor(o * 16.0) != o * 16.0) {
        Fail(where, "sample " + std::to_string(s) + " has offset " + std::to_string(o) +
                        "; offsets must be multiples of 1/16 in [0, 1)");
      }
    }
  }
}

}  // namespace

std::string SceneWhere(const scene::Scene& scene) {
  return scene.source.empty() ? std::string("scene") : scene.source.string();
}

SetupContext MakeSetupContext(const scene::Scene& scene, const RenderOptions& options,
                              const SamplePattern& pattern) {
  const std::string where = SceneWhere(scene);
  const int bits = options.subpixel_bits;
  if (!ValidSubpixelBits(bits)) {
    Fail(where, "subpixel_bits is " + std::to_string(bits) + "; use 4, 8, 12 or 16");
  }
  const double limit = GuardBandPx(bits);
  if (scene.width < 1 || scene.height < 1 || scene.width > limit || scene.height > limit) {
    Fail(where, "image size " + std::to_string(scene.width) + "x" +
                    std::to_string(scene.height) + " is outside 1.." +
                    std::to_string(static_cast<std::int64_t>(limit)) +
                    " pixels per axis, the fixed-point range at " + std::to_string(bits) +
                    " sub-pixel bits; lower subpixel_bits or the resolution");
  }
  ValidatePattern(pattern, where);
  scene::ValidateCamera(scene.camera, scene.width, scene.height, where);

  SetupContext context;
  context.planes = MakeFramePlanes(scene.camera.near, scene.camera.far, scene.width,
                                   scene.height, bits);
  context.width = scene.width;
  context.height = scene.height;
  context.subpixel_bits = bits;
  context.cull = options.cull;
  context.front_face = options.front_face;
  context.fast_depth = options.precision == Precision::kFast;
  for (const glm::dvec2& o : pattern.offsets) {
    context.sample_x.push_back(OffsetToFixed(o.x, bits));
    context.sample_y.push_back(OffsetToFixed(o.y, bits));
  }
  return context;
}

glm::dmat4 ViewProjection(const scene::Scene& scene, const RenderOptions& options) {
  const double aspect = static_cast<double>(scene.width) / scene.height;
  return scene::ProjectionMatrix(scene.camera, aspect, options.depth) *
         scene::ViewMatrix(scene.camera);
}

const scene::Mesh& InstanceMesh(const scene::Scene& scene, std::size_t i,
                                const std::string& where) {
  const scene::Instance& instance = scene.instances[i];
  if (instance.mesh >= scene.meshes.size()) {
    Fail(where, "uses mesh " + std::to_string(instance.mesh) + " but the scene has " +
                    std::to_string(scene.meshes.size()) + " meshes");
  }
  const scene::Mesh& mesh = scene.meshes[instance.mesh];
  if (mesh.indices.size() % 3 != 0) {
    Fail(where, "the index buffer has " + std::to_string(mesh.indices.size()) +
                    " entries, not a multiple of 3");
  }
  return mesh;
}

void AllocateSampleBuffers(const scene::Scene& scene, std::size_t samples_per_pixel,
                           const std::function<void()>& fill) {
  try {
    fill();
  } catch (const std::bad_alloc&) {
    Fail(SceneWhere(scene), "cannot allocate per-sample buffers for " +
                                std::to_string(scene.width) + "x" +
                                std::to_string(scene.height) + " pixels with " +
                                std::to_string(samples_per_pixel) + " samples each");
  }
}

void AddTriangleCounts(const SetupCounts& c, std::int64_t input, Stats& stats) {
  stats.Add("triangles.input", input);
  stats.Add("triangles.culled.frustum", c.frustum);
  stats.Add("triangles.culled.backface", c.backface);
  stats.Add("triangles.culled.zero_area", c.zero_area);
  stats.Add("triangles.culled.small", c.small);
  stats.Add("triangles.clipped", c.clipped);
  stats.Add("triangles.rasterized", c.rasterized);
}

void AccumulateCounts(SetupCounts& a, const SetupCounts& b) {
  a.frustum += b.frustum;
  a.backface += b.backface;
  a.zero_area += b.zero_area;
  a.small += b.small;
  a.rasterized += b.rasterized;
  a.clipped += b.clipped;
}

}  // namespace tessera::raster::detail
