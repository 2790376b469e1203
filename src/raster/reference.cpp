// The reference rasterizer's frame: validates the options against the
// fixed-point range, then for each instance alternates setup (which
// transforms the vertices of its batch, setup.h VertexWindow) and the sample
// loop over bounded batches of triangles, so submission order is kept and
// memory stays small.
#include <algorithm>
#include <cmath>
#include <string>

#include "raster/detail/clusters.h"
#include "raster/detail/frame.h"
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

void RasterizeFrame(const scene::Scene& scene, const RenderOptions& options,
                    const SetupContext& context, const detail::SampleTargets& targets,
                    Stats& stats) {
  const std::string where = detail::SceneWhere(scene);
  detail::SampleContext sample_context{context.width,     context.subpixel_bits,
                                       options.depth,     &context.sample_x,
                                       &context.sample_y, options.depth_test,
                                       options.precision};
  const glm::dmat4 view_projection = detail::ViewProjection(scene, options);
  for (const char* key : {"raster.vertex", "raster.frontend", "raster.backend"}) {
    stats.timings_ms[key] += 0.0;  // reported even for an empty scene
  }
  detail::SetupBatch batch;
  batch.triangles.reserve(kBatchTriangles);  // one piece per unclipped triangle
  std::int64_t input = 0, written = 0;
  for (std::size_t i = 0; i < scene.instances.size(); ++i) {
    const scene::Instance& instance = scene.instances[i];
    const std::string instance_where = where + ": instance " + std::to_string(i);
    const scene::Mesh& mesh = detail::InstanceMesh(scene, i, instance_where);
    const glm::dmat4 mvp = view_projection * instance.model;
    input += static_cast<std::int64_t>(mesh.num_triangles());
    const detail::ClusterCull clusters = detail::CullClusters(scene, i, mesh, options);
    detail::AddClusterCounts(clusters, stats);
    for (const detail::TriangleRange& range : clusters.kept) {
      for (std::size_t begin = range.begin; begin < range.end; begin += kBatchTriangles) {
        batch.triangles.clear();
        {
          // The batch's vertex stage is timed inside setup: raster.vertex,
          // and raster.frontend the rest.
          batch.vertex_ms = 0.0;
          ScopedTimer timer(stats, "raster.frontend");
          const std::size_t end = std::min(range.end, begin + kBatchTriangles);
          const detail::SetupSource source{&mesh, nullptr, begin, end, &instance_where, &mvp};
          detail::SetupTriangles(context, source, batch);
        }
        stats.timings_ms["raster.vertex"] += batch.vertex_ms;
        stats.timings_ms["raster.frontend"] -= batch.vertex_ms;
        ScopedTimer timer(stats, "raster.backend");
        for (const detail::RasterTriangle& t : batch.triangles) {
          written += detail::RasterizeTriangle(t, static_cast<std::uint32_t>(i),
                                               sample_context, targets);
        }
      }
    }
  }
  detail::AddTriangleCounts(batch.counts, input, stats);
  stats.Add("samples.written", written);
  stats.info["engine"] = "reference";
  stats.info["isa"] = "scalar";
  stats.info["precision"] = std::string(ToString(options.precision));
}

}  // namespace

void RasterizeReference(const scene::Scene& scene, const RenderOptions& options,
                        const SamplePattern& pattern, VisibilityBuffer& out, Stats& stats) {
  const SetupContext context = detail::MakeSetupContext(scene, options, pattern);
  detail::AllocateSampleBuffers(scene, pattern.offsets.size(), [&] {
    out.Reset(scene.width, scene.height, pattern, options.depth, /*with_barycentrics=*/false);
  });
  RasterizeFrame(scene, options, context, detail::SampleTargets{&out, nullptr}, stats);
}

void CountCoverage(const scene::Scene& scene, const RenderOptions& options,
                   const SamplePattern& pattern, CoverageCounts& counts, Stats& stats) {
  const SetupContext context = detail::MakeSetupContext(scene, options, pattern);
  detail::AllocateSampleBuffers(scene, pattern.offsets.size(), [&] {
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
