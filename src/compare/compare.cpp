// CompareBuffers: a tight pass over every sample finds the (few) mismatches
// and accumulates the depth error of samples that agree; only mismatches are
// classified, against the scene's exact geometry. ErrorImage paints the
// worst class per pixel.
#include "compare/compare.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "compare/detail/classify.h"

namespace tessera::compare {
namespace {

std::string SizeText(const VisibilityBuffer& b) {
  return std::to_string(b.width) + "x" + std::to_string(b.height) + "x" +
         std::to_string(b.pattern.count());
}

void ValidateBuffer(const VisibilityBuffer& b, const std::string& name) {
  const std::size_t n =
      static_cast<std::size_t>(std::max(b.width, 0)) * std::max(b.height, 0) * b.pattern.count();
  if (b.width <= 0 || b.height <= 0 || b.pattern.count() == 0 || b.depth.size() != n ||
      b.mesh_id.size() != n || b.prim_id.size() != n ||
      (b.has_barycentrics() && (b.b1.size() != n || b.b2.size() != n))) {
    Fail("compare", "the " + name + " buffer (" + SizeText(b) +
                        ") is empty or its arrays do not match its size");
  }
}

void ValidateInputs(const VisibilityBuffer& raster, const VisibilityBuffer& truth,
                    const scene::Scene& scene, const RenderOptions& options) {
  ValidateBuffer(raster, "raster");
  ValidateBuffer(truth, "truth");
  if (raster.width != truth.width || raster.height != truth.height ||
      raster.pattern.offsets != truth.pattern.offsets) {
    Fail("compare", "the raster buffer is " + SizeText(raster) + " but the truth buffer is " +
                        SizeText(truth) + " (width x height x samples, same pattern needed)");
  }
  if (raster.width != scene.width || raster.height != scene.height) {
    Fail("compare", "the buffers are " + std::to_string(raster.width) + "x" +
                        std::to_string(raster.height) + " but the scene is " +
                        std::to_string(scene.width) + "x" + std::to_string(scene.height));
  }
  if (raster.depth_format != truth.depth_format || raster.depth_format != options.depth) {
    Fail("compare", "depth formats differ: raster " + std::string(ToString(raster.depth_format)) +
                        ", truth " + std::string(ToString(truth.depth_format)) + ", options " +
                        std::string(ToString(options.depth)));
  }
  if (options.subpixel_bits < 0 || options.subpixel_bits > 30) {
    Fail("compare", "subpixel_bits " + std::to_string(options.subpixel_bits) + " is outside 0..30");
  }
}

// Ids of a mismatching sample index the scene's geometry; check them first.
detail::Hit CheckedHit(const VisibilityBuffer& b, std::size_t i, const scene::Scene& scene,
                       const char* name) {
  const detail::Hit hit{b.mesh_id[i], b.prim_id[i]};
  if (!hit.valid()) return hit;
  auto fail = [&](const std::string& what) {
    Fail("compare", std::string(name) + " sample " + std::to_string(i) + " " + what);
  };
  if (hit.mesh >= scene.instances.size()) {
    fail("names mesh " + std::to_string(hit.mesh) + " but the scene has " +
         std::to_string(scene.instances.size()) + " meshes");
  }
  const scene::Instance& instance = scene.instances[hit.mesh];
  if (instance.mesh >= scene.meshes.size()) {
    fail("names an instance of mesh " + std::to_string(instance.mesh) + " that does not exist");
  }
  const scene::Mesh& mesh = scene.meshes[instance.mesh];
  if (hit.prim >= mesh.num_triangles()) {
    fail("names triangle " + std::to_string(hit.prim) + " of mesh " + std::to_string(hit.mesh) +
         " which has " + std::to_string(mesh.num_triangles()) + " triangles");
  }
  for (int k = 0; k < 3; ++k) {
    const std::uint32_t v = mesh.indices[3 * static_cast<std::size_t>(hit.prim) + k];
    if (v >= mesh.x.size() || v >= mesh.y.size() || v >= mesh.z.size()) {
      fail("names triangle " + std::to_string(hit.prim) + " which uses vertex " +
           std::to_string(v) + " beyond the mesh's " + std::to_string(mesh.x.size()));
    }
  }
  return hit;
}

}  // namespace

Report CompareBuffers(const VisibilityBuffer& raster, const VisibilityBuffer& truth,
                      const scene::Scene& scene, const RenderOptions& options) {
  ValidateInputs(raster, truth, scene, options);
  Report report;
  const std::size_t n = raster.num_samples();
  report.samples = static_cast<std::int64_t>(n);
  report.classes.assign(n, SampleClass::kAgree);

  // The agree pass: branch-light, no geometry, over every sample.
  std::vector<std::size_t> mismatches;
  double sum_sq = 0.0;
  double max_error = 0.0;
  std::int64_t depth_samples = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (raster.mesh_id[i] != truth.mesh_id[i] || raster.prim_id[i] != truth.prim_id[i]) {
      mismatches.push_back(i);
    } else if (raster.mesh_id[i] != kNoHit) {
      const double e = std::fabs(static_cast<double>(raster.depth[i]) - truth.depth[i]);
      sum_sq += e * e;
      max_error = std::fmax(max_error, e);
      ++depth_samples;
    }
  }
  report.depth_samples = depth_samples;
  report.depth_error_max = max_error;
  report.depth_error_rms = depth_samples > 0 ? std::sqrt(sum_sq / depth_samples) : 0.0;

  detail::TriangleCache cache(scene, options.depth);
  const std::size_t per_pixel = raster.pattern.offsets.size();
  for (const std::size_t i : mismatches) {
    const std::size_t pixel = i / per_pixel;
    const int x = static_cast<int>(pixel % raster.width);
    const int y = static_cast<int>(pixel / raster.width);
    const glm::dvec2 s = raster.SamplePosition(x, y, static_cast<int>(i % per_pixel));
    const detail::Hit a = CheckedHit(raster, i, scene, "raster");
    const detail::Hit b = CheckedHit(truth, i, scene, "truth");
    report.classes[i] = detail::ClassifyMismatch(cache, options, s, a, b);
  }
  report.agree = report.samples - static_cast<std::int64_t>(mismatches.size());
  for (const std::size_t i : mismatches) detail::CountClass(report.classes[i], report);
  return report;
}

Image ErrorImage(const Report& report, const VisibilityBuffer& buffer) {
  if (report.classes.size() != buffer.num_samples() || buffer.pattern.count() == 0) {
    Fail("compare", "the report has " + std::to_string(report.classes.size()) +
                        " samples but the buffer has " + std::to_string(buffer.num_samples()));
  }
  // Linear RGBA per class; agree is dark grey where a surface is seen.
  const glm::vec4 kEmpty(0.0f, 0.0f, 0.0f, 1.0f);
  const glm::vec4 kSeen(0.1f, 0.1f, 0.1f, 1.0f);
  const glm::vec4 kColours[] = {
      kSeen, glm::vec4(1.0f, 1.0f, 0.0f, 1.0f), glm::vec4(0.0f, 0.0f, 1.0f, 1.0f),
      glm::vec4(1.0f, 0.0f, 1.0f, 1.0f), glm::vec4(1.0f, 0.0f, 0.0f, 1.0f)};
  Image image;
  image.width = buffer.width;
  image.height = buffer.height;
  image.pixels.assign(static_cast<std::size_t>(buffer.width) * buffer.height, kEmpty);
  const int count = buffer.pattern.count();
  for (int y = 0; y < buffer.height; ++y) {
    for (int x = 0; x < buffer.width; ++x) {
      SampleClass worst = SampleClass::kAgree;
      bool seen = false;
      for (int s = 0; s < count; ++s) {
        const std::size_t i = buffer.Index(x, y, s);
        worst = std::max(worst, report.classes[i]);
        seen = seen || buffer.mesh_id[i] != kNoHit;
      }
      if (worst != SampleClass::kAgree || seen) {
        image.at(x, y) = kColours[static_cast<int>(worst)];
      }
    }
  }
  return image;
}

}  // namespace tessera::compare
