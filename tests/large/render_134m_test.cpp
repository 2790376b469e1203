// The opt-in large-mesh tests, part 2: terrain_134m rendered at 1080p by the
// tiled engine within the peak-memory budget (1.25 × the mesh's bytes plus
// the frame's buffers), and a crop of that frame verified against Embree:
// the crop keeps every triangle that can reach its samples, so its raster
// must equal the full frame there, and its ray-cast truth must agree.
#include <algorithm>

#include "large/terrain.h"

namespace tessera::large {
namespace {

// Bytes of a z-buffer's VisibilityBuffer: depth, mesh id, prim id per
// sample (no stored barycentrics).
std::int64_t FrameBytes(const VisibilityBuffer& v) {
  return static_cast<std::int64_t>(v.num_samples() * 12);
}

struct Rect {
  int x0, y0, x1, y1;  // pixels [x0, x1) × [y0, y1)
};

// Triangles that may cover a sample of `rect`: a triangle is dropped only
// when all three vertices lie in front of the eye and beyond the same side
// of the rectangle grown by 2 px (Cohen-Sutherland outcodes in clip space).
std::vector<std::uint32_t> CropTriangles(const scene::Scene& s, const Rect& rect) {
  const scene::Mesh& mesh = s.meshes.front();
  const glm::dmat4 clip_from_world =
      scene::ProjectionMatrix(s.camera, static_cast<double>(s.width) / s.height,
                              DepthFormat::kF32Reversed) *
      scene::ViewMatrix(s.camera);
  // NDC bounds of the grown rectangle (screen y points down).
  const double lx = 2.0 * (rect.x0 - 2) / s.width - 1.0, hx = 2.0 * (rect.x1 + 2) / s.width - 1.0;
  const double ly = 1.0 - 2.0 * (rect.y1 + 2) / s.height;
  const double hy = 1.0 - 2.0 * (rect.y0 - 2) / s.height;
  std::vector<std::uint8_t> code(mesh.num_vertices());
  for (std::size_t v = 0; v < code.size(); ++v) {
    const glm::dvec4 c = clip_from_world * glm::dvec4(mesh.x[v], mesh.y[v], mesh.z[v], 1.0);
    if (c.w <= 0.0) continue;  // behind the eye: no side is certain
    code[v] = static_cast<std::uint8_t>((c.x < lx * c.w) | (c.x > hx * c.w) << 1 |
                                        (c.y < ly * c.w) << 2 | (c.y > hy * c.w) << 3);
  }
  std::vector<std::uint32_t> kept;
  for (std::size_t t = 0; t < mesh.num_triangles(); ++t) {
    const std::uint32_t* tri = &mesh.indices[3 * t];
    if ((code[tri[0]] & code[tri[1]] & code[tri[2]]) == 0) {
      kept.push_back(static_cast<std::uint32_t>(t));
    }
  }
  return kept;
}

// The kept triangles with their vertices compacted, same order.
scene::Mesh CropMesh(const scene::Mesh& mesh, const std::vector<std::uint32_t>& kept) {
  std::vector<std::uint32_t> remap(mesh.num_vertices(), kNoHit);
  scene::Mesh crop;
  for (std::uint32_t t : kept) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh.indices[3 * t + k];
      if (remap[v] == kNoHit) {
        remap[v] = static_cast<std::uint32_t>(crop.x.size());
        crop.x.push_back(mesh.x[v]);
        crop.y.push_back(mesh.y[v]);
        crop.z.push_back(mesh.z[v]);
      }
      crop.indices.push_back(remap[v]);
    }
  }
  return crop;
}

// Samples of `rect` where the full frame and the crop's frame differ (the
// crop's primitive ids mapped back through `kept`).
std::int64_t CropDifferences(const VisibilityBuffer& full, const VisibilityBuffer& crop,
                             const std::vector<std::uint32_t>& kept, const Rect& rect) {
  std::int64_t differ = 0;
  for (int y = rect.y0; y < rect.y1; ++y) {
    for (int x = rect.x0; x < rect.x1; ++x) {
      for (int s = 0; s < full.pattern.count(); ++s) {
        const std::size_t i = full.Index(x, y, s);
        const std::uint32_t prim = crop.prim_id[i] == kNoHit ? kNoHit : kept[crop.prim_id[i]];
        differ += full.prim_id[i] != prim || full.mesh_id[i] != crop.mesh_id[i] ||
                  full.depth[i] != crop.depth[i];
      }
    }
  }
  return differ;
}

void PrintStages(const Stats& stats) {
  for (const auto& [key, ms] : stats.timings_ms) std::printf("large:   %-28s %9.1f ms\n",
                                                             key.c_str(), ms);
}

TEST(Large, Terrain134mRendersAt1080pAndACropAgreesWithEmbree) {
  Loaded loaded = LoadTerrain();
  const std::int64_t mesh_bytes = MeshBytes(loaded.scene.meshes.front());
  RenderOptions options;  // the tiled engine, every thread, the default depth
  ResetPeakRss();
  const std::int64_t before_frame = CurrentRssBytes();
  api::Frame full = api::Renderer(options).Render(loaded.scene);
  const std::int64_t frame_peak = PeakRssBytes();
  const std::int64_t budget =
      loaded.baseline_rss + mesh_bytes * 5 / 4 + FrameBytes(full.visibility);
  std::printf("large: render 1920x1080 %.0f ms (%.1f Mtri/s), %lld rasterized; peak RSS %.0f "
              "MiB = mesh %.0f + other %.0f MiB; budget %.0f MiB\n",
              full.stats.timings_ms["frame"],
              loaded.scene.meshes.front().num_triangles() / full.stats.timings_ms["frame"] / 1e3,
              static_cast<long long>(full.stats.counts["triangles.rasterized"]),
              frame_peak / kMiB, mesh_bytes / kMiB, (frame_peak - before_frame) / kMiB,
              budget / kMiB);
  PrintStages(full.stats);
  EXPECT_LE(frame_peak, budget) << "peak RSS of the frame exceeds 1.25 x mesh + frame buffers";
  EXPECT_GT(full.stats.counts["triangles.rasterized"], 0);

  // A 256×256 crop at the image centre, verified against Embree.
  const Rect rect{832, 412, 1088, 668};
  const std::vector<std::uint32_t> kept = CropTriangles(loaded.scene, rect);
  scene::Scene crop;  // the camera, size and instance of the full scene, not its mesh
  crop.camera = loaded.scene.camera;
  crop.instances = loaded.scene.instances;
  crop.meshes.push_back(CropMesh(loaded.scene.meshes.front(), kept));
  loaded.scene.meshes.clear();  // frees the full mesh before Embree builds
  ResetPeakRss();
  const std::int64_t before_verify = CurrentRssBytes();
  const api::Verification v = api::Verify(crop, options);
  ASSERT_TRUE(v.truth.stats.timings_ms.count("truth.build"));
  const std::int64_t verify_peak = PeakRssBytes() - before_verify;
  const double per_triangle = static_cast<double>(verify_peak) / kept.size();
  std::printf("large: crop %dx%d keeps %zu triangles; BVH build %.0f ms, trace %.0f ms; verify "
              "peak +%.0f MiB (%.0f B/triangle: %.1f GiB for all 134M)\n",
              rect.x1 - rect.x0, rect.y1 - rect.y0, kept.size(),
              v.truth.stats.timings_ms.at("truth.build"), v.truth.stats.timings_ms.at("frame"),
              verify_peak / kMiB, per_triangle, per_triangle * kTerrainTriangles / (kMiB * 1024));
  std::printf("large: crop verify: %lld samples, %lld agree, %lld edge, %lld depth_tie, %lld "
              "unexplained\n",
              static_cast<long long>(v.report.samples), static_cast<long long>(v.report.agree),
              static_cast<long long>(v.report.edge), static_cast<long long>(v.report.depth_tie),
              static_cast<long long>(v.report.unexplained));
  EXPECT_EQ(v.report.unexplained, 0);
  EXPECT_EQ(CropDifferences(full.visibility, v.raster.visibility, kept, rect), 0);
}

}  // namespace
}  // namespace tessera::large
