// CompareABuffer: an A-buffer frame against the transparency truth. Coverage:
// per sample, the list of surfaces seen through (front to back, up to the
// first opaque one) of each side; a sample whose lists differ is classified
// by its first difference with the z-buffer's classes. Colour: the resolved
// pixels, with the bound that the differing samples justify.
#include <algorithm>
#include <cmath>
#include <string>

#include "compare/compare.h"
#include "compare/detail/classify.h"

namespace tessera::compare {
namespace {

constexpr const char* kWhere = "compare (A-buffer)";

std::string SizeText(int width, int height, int samples) {
  return std::to_string(width) + "x" + std::to_string(height) + "x" + std::to_string(samples);
}

void ValidateLists(const SurfaceLists& l, const scene::Scene& scene, const std::string& name) {
  const std::size_t pixels = static_cast<std::size_t>(std::max(l.width, 0)) * std::max(l.height, 0);
  const std::size_t n = pixels * l.pattern.offsets.size();
  if (l.width != scene.width || l.height != scene.height || l.pattern.count() == 0 ||
      l.first.size() != n + 1) {
    Fail(kWhere, "the " + name + " lists are " + SizeText(l.width, l.height, l.pattern.count()) +
                     " with " + std::to_string(l.first.size()) + " offsets but the scene is " +
                     std::to_string(scene.width) + "x" + std::to_string(scene.height));
  }
  if (l.first.front() != 0 || l.first.back() != l.mesh_id.size() ||
      l.prim_id.size() != l.mesh_id.size() || !std::is_sorted(l.first.begin(), l.first.end())) {
    Fail(kWhere, "the " + name + " lists' offsets do not index their " +
                     std::to_string(l.mesh_id.size()) + " entries in order");
  }
  if (!l.approximated.empty() && l.approximated.size() != pixels) {
    Fail(kWhere, "the " + name + " lists flag " + std::to_string(l.approximated.size()) +
                     " pixels as approximated or not, for " + std::to_string(pixels) + " pixels");
  }
  for (std::size_t j = 0; j < l.mesh_id.size(); ++j) {
    const std::uint32_t mesh = l.mesh_id[j];
    const bool valid_mesh = mesh < scene.instances.size() &&
                            scene.instances[mesh].mesh < scene.meshes.size();
    if (!valid_mesh || l.prim_id[j] >= scene.meshes[scene.instances[mesh].mesh].num_triangles()) {
      Fail(kWhere, "the " + name + " lists' entry " + std::to_string(j) + " names triangle " +
                       std::to_string(l.prim_id[j]) + " of mesh " + std::to_string(mesh) +
                       ", which the scene does not have");
    }
    const scene::Mesh& m = scene.meshes[scene.instances[mesh].mesh];
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t v = m.indices[3 * static_cast<std::size_t>(l.prim_id[j]) + c];
      if (v >= m.x.size() || v >= m.y.size() || v >= m.z.size()) {
        Fail(kWhere, "triangle " + std::to_string(l.prim_id[j]) + " of mesh " +
                         std::to_string(mesh) + " uses vertex " + std::to_string(v) +
                         " beyond the mesh's " + std::to_string(m.x.size()));
      }
    }
  }
}

void ValidateInputs(const SurfaceLists& a, const SurfaceLists& t, const ResolvedPair& images,
                    const scene::Scene& scene, const RenderOptions& options) {
  ValidateLists(a, scene, "A-buffer");
  ValidateLists(t, scene, "truth");
  if (a.pattern.offsets != t.pattern.offsets) {
    Fail(kWhere, "the A-buffer's " + std::to_string(a.pattern.count()) +
                     " sample positions are not the truth's " +
                     std::to_string(t.pattern.count()));
  }
  if (a.depth_format != options.depth || t.depth_format != options.depth) {
    Fail(kWhere, "depth formats differ: A-buffer " + std::string(ToString(a.depth_format)) +
                     ", truth " + std::string(ToString(t.depth_format)) + ", options " +
                     std::string(ToString(options.depth)));
  }
  for (const Image* image : {images.abuffer, images.truth}) {
    if (image == nullptr || image->width != scene.width || image->height != scene.height ||
        image->pixels.size() != static_cast<std::size_t>(scene.width) * scene.height) {
      Fail(kWhere, "a resolved image is missing or not the scene's size");
    }
  }
  if (!(images.colour_max >= 0.0) || !std::isfinite(images.colour_max)) {
    Fail(kWhere, "the colour bound must be finite and >= 0");
  }
  if (options.subpixel_bits < 0 || options.subpixel_bits > 30) {
    Fail(kWhere, "subpixel_bits " + std::to_string(options.subpixel_bits) + " is outside 0..30");
  }
}

// Index of the first entry where sample i's lists differ, or -1 if equal.
std::ptrdiff_t FirstDifference(const SurfaceLists& a, const SurfaceLists& t, std::size_t i) {
  const std::uint32_t na = a.first[i + 1] - a.first[i];
  const std::uint32_t nt = t.first[i + 1] - t.first[i];
  const std::uint32_t common = std::min(na, nt);
  for (std::uint32_t k = 0; k < common; ++k) {
    const std::size_t ja = a.first[i] + k;
    const std::size_t jt = t.first[i] + k;
    if (a.mesh_id[ja] != t.mesh_id[jt] || a.prim_id[ja] != t.prim_id[jt]) return k;
  }
  return na == nt ? -1 : static_cast<std::ptrdiff_t>(common);
}

detail::Hit EntryAt(const SurfaceLists& l, std::size_t i, std::ptrdiff_t k) {
  const std::size_t j = l.first[i] + static_cast<std::size_t>(k);
  if (j >= l.first[i + 1]) return {};
  return {l.mesh_id[j], l.prim_id[j]};
}

// Classifies every sample; returns per pixel the number of differing samples.
std::vector<int> CompareCoverage(const SurfaceLists& a, const SurfaceLists& t,
                                 const scene::Scene& scene, const RenderOptions& options,
                                 ABufferReport& out) {
  Report& report = out.coverage;
  const std::size_t n = a.num_samples();
  const std::size_t count = a.pattern.offsets.size();
  report.samples = static_cast<std::int64_t>(n);
  report.classes.assign(n, SampleClass::kAgree);
  std::vector<int> differing(n / count, 0);
  detail::TriangleCache cache(scene, options.depth);
  for (std::size_t i = 0; i < n; ++i) {
    const std::ptrdiff_t k = FirstDifference(a, t, i);
    const std::size_t pixel = i / count;
    if (k >= 0) ++differing[pixel];
    const bool approximated = !a.approximated.empty() && a.approximated[pixel] != 0;
    if (k >= 0 && approximated) {
      ++out.approximated_samples;
    } else if (k >= 0) {
      const int x = static_cast<int>(pixel % a.width);
      const int y = static_cast<int>(pixel / a.width);
      const glm::dvec2 s = glm::dvec2(x, y) + a.pattern.offsets[i % count];
      report.classes[i] = detail::ClassifyMismatch(cache, options, s, EntryAt(a, i, k),
                                                   EntryAt(t, i, k));
    }
    detail::CountClass(report.classes[i], report);
  }
  return differing;
}

void CompareColour(const ResolvedPair& images, const std::vector<int>& differing, int count,
                   const std::vector<std::uint8_t>& approximated, ABufferReport& out) {
  glm::dvec4 sum_sq(0.0);
  std::int64_t checked = 0;
  for (std::size_t p = 0; p < differing.size(); ++p) {
    const glm::dvec4 error =
        glm::abs(glm::dvec4(images.abuffer->pixels[p]) - glm::dvec4(images.truth->pixels[p]));
    if (!approximated.empty() && approximated[p] != 0) {
      ++out.approximated_pixels;
      out.approximated_colour_error_max = glm::max(out.approximated_colour_error_max, error);
      continue;
    }
    out.colour_error_max = glm::max(out.colour_error_max, error);
    sum_sq += error * error;
    ++checked;
    // k of n samples differ: each may change its composite by up to the
    // largest value a composite takes (colour_max for RGB, 1 for alpha).
    const double fraction = static_cast<double>(differing[p]) / count;
    const glm::dvec4 bound =
        fraction * glm::dvec4(glm::dvec3(images.colour_max), 1.0) + kColourEpsilon;
    bool exceeded = false;
    for (int c = 0; c < 4; ++c) {
      exceeded = exceeded || error[c] > bound[c];
      out.colour_bound_ratio_max = std::max(out.colour_bound_ratio_max, error[c] / bound[c]);
    }
    out.colour_bound_exceeded += exceeded ? 1 : 0;
  }
  if (checked > 0) out.colour_error_rms = glm::sqrt(sum_sq / static_cast<double>(checked));
}

}  // namespace

SurfaceLists ListsOfFragments(const FragmentBuffer& b) {
  const std::size_t pixels = b.num_pixels();
  const int count = b.pattern.count();
  if (b.width <= 0 || b.height <= 0 || count <= 0 || count > kMaxFragmentSamples ||
      b.first.size() != pixels + 1 || b.first.front() != 0 ||
      b.first.back() != b.fragments.size() || !std::is_sorted(b.first.begin(), b.first.end()) ||
      (!b.approximated.empty() && b.approximated.size() != pixels)) {
    Fail(kWhere, "the fragment buffer (" + SizeText(b.width, b.height, count) + ", " +
                     std::to_string(b.fragments.size()) + " fragments) is malformed");
  }
  if (const std::string problem = b.CrossingProblem(); !problem.empty()) Fail(kWhere, problem);
  SurfaceLists l;
  l.width = b.width;
  l.height = b.height;
  l.pattern = b.pattern;
  l.depth_format = b.depth_format;
  l.approximated = b.approximated;
  l.first.reserve(pixels * count + 1);
  l.first.push_back(0);
  std::vector<std::uint32_t> order;
  for (std::size_t p = 0; p < pixels; ++p) {
    for (int s = 0; s < count; ++s) {
      b.SampleOrder(p, s, order);
      for (const std::uint32_t j : order) {
        const Fragment& f = b.fragments[j];
        l.mesh_id.push_back(f.mesh_id);
        l.prim_id.push_back(f.prim_id);
        if (f.alpha >= 1.0f) break;
      }
      l.first.push_back(static_cast<std::uint32_t>(l.mesh_id.size()));
    }
  }
  return l;
}

ABufferReport CompareABuffer(const SurfaceLists& abuffer, const SurfaceLists& truth,
                             const ResolvedPair& images, const scene::Scene& scene,
                             const RenderOptions& options) {
  ValidateInputs(abuffer, truth, images, scene, options);
  ABufferReport out;
  out.pixels = static_cast<std::int64_t>(abuffer.num_samples() / abuffer.pattern.offsets.size());
  const std::vector<int> differing = CompareCoverage(abuffer, truth, scene, options, out);
  CompareColour(images, differing, abuffer.pattern.count(), abuffer.approximated, out);
  return out;
}

}  // namespace tessera::compare
