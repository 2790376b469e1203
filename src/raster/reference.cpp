// The reference rasterizer's frame: validates the options against the
// fixed-point range, then for each instance runs the vertex stage over all
// its vertices and alternates setup and the sample loop over bounded batches
// of triangles, so submission order is kept and memory stays small.
#include <algorithm>
#include <cmath>
#include <new>
#include <string>

#include "raster/detail/fixed.h"
#include "raster/detail/setup.h"
#include "raster/detail/tile.h"
#include "raster/detail/vertex.h"
#include "raster/raster.h"

namespace tessera::raster {

namespace {

using detail::SetupContext;

// Triangles set up per batch before the sample loop runs over them: big
// enough that the per-batch timer cost vanishes, small enough that the
// batch's RasterTriangles stay in cache-sized memory (~0.5 MB).
constexpr std::size_t kBatchTriangles = 2048;

std::string Where(const scene::Scene& scene) {
  return scene.source.empty() ? std::string("scene") : scene.source.string();
}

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

SetupContext MakeContext(const scene::Scene& scene, const RenderOptions& options,
                         const SamplePattern& pattern) {
  const std::string where = Where(scene);
  const int bits = options.subpixel_bits;
  if (!detail::ValidSubpixelBits(bits)) {
    Fail(where, "subpixel_bits is " + std::to_string(bits) + "; use 4, 8, 12 or 16");
  }
  const double limit = detail::GuardBandPx(bits);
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
  context.planes = detail::MakeFramePlanes(scene.camera.near, scene.camera.far, scene.width,
                                           scene.height, bits);
  context.width = scene.width;
  context.height = scene.height;
  context.subpixel_bits = bits;
  context.cull = options.cull;
  context.front_face = options.front_face;
  for (const glm::dvec2& o : pattern.offsets) {
    context.sample_x.push_back(detail::OffsetToFixed(o.x, bits));
    context.sample_y.push_back(detail::OffsetToFixed(o.y, bits));
  }
  return context;
}

// Resets a per-sample array, turning an allocation failure into an Error.
template <typename Fn>
void Allocate(const std::string& where, const scene::Scene& scene, std::size_t samples, Fn fn) {
  try {
    fn();
  } catch (const std::bad_alloc&) {
    Fail(where, "cannot allocate per-sample buffers for " + std::to_string(scene.width) + "x" +
                    std::to_string(scene.height) + " pixels with " + std::to_string(samples) +
                    " samples each");
  }
}

void AddCounts(const detail::SetupCounts& c, std::int64_t input, Stats& stats) {
  stats.Add("triangles.input", input);
  stats.Add("triangles.culled.frustum", c.frustum);
  stats.Add("triangles.culled.backface", c.backface);
  stats.Add("triangles.culled.zero_area", c.zero_area);
  stats.Add("triangles.culled.small", c.small);
  stats.Add("triangles.clipped", c.clipped);
  stats.Add("triangles.rasterized", c.rasterized);
}

void RasterizeFrame(const scene::Scene& scene, const RenderOptions& options,
                    const SetupContext& context, const detail::SampleTargets& targets,
                    Stats& stats) {
  const std::string where = Where(scene);
  detail::SampleContext sample_context{context.width, context.subpixel_bits, options.depth,
                                       &context.sample_x, &context.sample_y};
  const double aspect = static_cast<double>(scene.width) / scene.height;
  const glm::dmat4 view_projection =
      scene::ProjectionMatrix(scene.camera, aspect, options.depth) *
      scene::ViewMatrix(scene.camera);
  for (const char* key : {"raster.vertex", "raster.setup", "raster.tiles"}) {
    stats.timings_ms[key] += 0.0;  // reported even for an empty scene
  }
  detail::ClipSpaceVertices vertices;
  detail::SetupBatch batch;
  std::int64_t input = 0, written = 0;
  for (std::size_t i = 0; i < scene.instances.size(); ++i) {
    const scene::Instance& instance = scene.instances[i];
    const std::string instance_where = where + ": instance " + std::to_string(i);
    if (instance.mesh >= scene.meshes.size()) {
      Fail(instance_where, "uses mesh " + std::to_string(instance.mesh) + " but the scene has " +
                               std::to_string(scene.meshes.size()) + " meshes");
    }
    const scene::Mesh& mesh = scene.meshes[instance.mesh];
    if (mesh.indices.size() % 3 != 0) {
      Fail(instance_where, "the index buffer has " + std::to_string(mesh.indices.size()) +
                               " entries, not a multiple of 3");
    }
    {
      ScopedTimer timer(stats, "raster.vertex");
      detail::TransformVertices(mesh, view_projection * instance.model, context.planes,
                                vertices);
    }
    const std::size_t num_triangles = mesh.num_triangles();
    input += static_cast<std::int64_t>(num_triangles);
    for (std::size_t begin = 0; begin < num_triangles; begin += kBatchTriangles) {
      batch.triangles.clear();
      {
        ScopedTimer timer(stats, "raster.setup");
        const detail::SetupSource source{&mesh, &vertices, begin,
                                         std::min(num_triangles, begin + kBatchTriangles),
                                         &instance_where};
        detail::SetupTriangles(context, source, batch);
      }
      ScopedTimer timer(stats, "raster.tiles");
      for (const detail::RasterTriangle& t : batch.triangles) {
        written += detail::RasterizeTriangle(t, static_cast<std::uint32_t>(i), sample_context,
                                             targets);
      }
    }
  }
  AddCounts(batch.counts, input, stats);
  stats.Add("samples.written", written);
  stats.info["engine"] = "reference";
  stats.info["isa"] = "scalar";
}

}  // namespace

void RasterizeReference(const scene::Scene& scene, const RenderOptions& options,
                        const SamplePattern& pattern, VisibilityBuffer& out, Stats& stats) {
  const SetupContext context = MakeContext(scene, options, pattern);
  Allocate(Where(scene), scene, pattern.offsets.size(),
           [&] { out.Reset(scene.width, scene.height, pattern, options.depth); });
  RasterizeFrame(scene, options, context, detail::SampleTargets{&out, nullptr}, stats);
}

void CountCoverage(const scene::Scene& scene, const RenderOptions& options,
                   const SamplePattern& pattern, CoverageCounts& counts, Stats& stats) {
  const SetupContext context = MakeContext(scene, options, pattern);
  Allocate(Where(scene), scene, pattern.offsets.size(), [&] {
    counts.width = scene.width;
    counts.height = scene.height;
    counts.samples_per_pixel = pattern.count();
    const std::size_t n = static_cast<std::size_t>(scene.width) * scene.height * pattern.count();
    counts.front.assign(n, 0);
    counts.back.assign(n, 0);
  });
  RasterizeFrame(scene, options, context, detail::SampleTargets{nullptr, &counts}, stats);
}

}  // namespace tessera::raster
