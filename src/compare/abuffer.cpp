// CompareABuffer: an A-buffer frame against the transparency truth. Coverage:
// per sample, the list of surfaces seen through (front to back, up to the
// first opaque one) of each side; a sample whose lists differ is classified
// by its first difference with the z-buffer's classes. Colour: the resolved
// pixels, with the bound that the differing samples justify.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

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
  if (!l.merged_depth.empty() && l.merged_depth.size() != l.mesh_id.size()) {
    Fail(kWhere, "the " + name + " lists have " + std::to_string(l.merged_depth.size()) +
                     " merge depths for " + std::to_string(l.mesh_id.size()) + " entries");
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

// Whether sample i's lists hold the same entries in the same order.
bool SameList(const SurfaceLists& a, const SurfaceLists& t, std::size_t i) {
  const std::uint32_t na = a.first[i + 1] - a.first[i];
  if (na != t.first[i + 1] - t.first[i]) return false;
  for (std::uint32_t k = 0; k < na; ++k) {
    const std::size_t ja = a.first[i] + k, jt = t.first[i] + k;
    if (a.mesh_id[ja] != t.mesh_id[jt] || a.prim_id[ja] != t.prim_id[jt]) return false;
  }
  return true;
}

// One sample's two lists, as hits, and where each entry of the A-buffer's
// sits in the truth's (-1: not there).
struct SampleLists {
  std::vector<detail::Hit> a, t;
  std::vector<int> in_t;
  bool Paired(const detail::Hit& h, const std::vector<detail::Hit>& other) const {
    return std::find(other.begin(), other.end(), h) != other.end();
  }
};

// Classifies a sample whose lists differ (docs/verification.md, "The
// A-buffer against the transparency truth"): every entry one list has and
// the other lacks, and every pair of shared entries in the other order, is
// explained or not; the sample takes the worst class.
class SampleClassifier {
 public:
  SampleClassifier(const SurfaceLists& a, const SurfaceLists& t, const scene::Scene& scene,
                   const RenderOptions& options, detail::TriangleCache& cache)
      : a_(a), t_(t), scene_(scene), options_(options), cache_(cache) {}

  /// The class of sample i, whose lists differ. In an approximated pixel
  /// only the part of each list in front of the sample's first merged
  /// fragment is compared: the A-buffer's entries before it, and of the
  /// truth's those entries and the surfaces nearer than that fragment's
  /// nearest depth by more than the format can tell apart (every surface
  /// merged into it is at or behind that depth at its covered samples, so
  /// none of those was merged away); kAgree when those parts agree.
  SampleClass Classify(std::size_t i, bool approximated) {
    Load(i);
    const glm::dvec2 s = Position(i);
    if (approximated) {
      KeepFrontOfMerge(i, s);
      if (lists_.a == lists_.t) return SampleClass::kAgree;
    }
    Pair();
    SampleClass worst = SampleClass::kAgree;
    // Entries of one side only, each explained by the best of: a coverage
    // difference (an edge) or a tie with the far plane; the other side
    // seeing another surface there instead (an edge of either, or a depth
    // tie: ClassifyMismatch of the two); or being hidden on the other side
    // by a surface that side ends on and this one lacks (explained as that
    // surface is).
    for (int side = 0; side < 2; ++side) {
      const std::vector<detail::Hit>& mine = side == 0 ? lists_.a : lists_.t;
      const std::vector<detail::Hit>& other = side == 0 ? lists_.t : lists_.a;
      for (const detail::Hit& h : mine) {
        if (lists_.Paired(h, other)) continue;
        SampleClass c = Alone(side, h, s);
        for (const detail::Hit& v : other) {
          if (c == SampleClass::kEdge) break;
          if (lists_.Paired(v, mine)) continue;
          c = std::min(c, side == 0 ? detail::ClassifyMismatch(cache_, options_, s, h, v)
                                    : detail::ClassifyMismatch(cache_, options_, s, v, h));
        }
        if (c == SampleClass::kUnexplained && !other.empty() && Opaque(other.back()) &&
            !lists_.Paired(other.back(), mine) && Behind(h, other.back(), s)) {
          c = Alone(1 - side, other.back(), s);
        }
        worst = std::max(worst, c);
      }
    }
    // Shared entries in the other order: a depth tie, or under the zmin
    // order the pixel's order where their intervals overlap.
    for (std::size_t x = 0; x < lists_.a.size(); ++x) {
      if (lists_.in_t[x] < 0) continue;
      for (std::size_t y = x + 1; y < lists_.a.size(); ++y) {
        if (lists_.in_t[y] < 0 || lists_.in_t[y] > lists_.in_t[x]) continue;
        SampleClass c = detail::ClassifyMismatch(cache_, options_, s, lists_.a[x], lists_.a[y]);
        if (c == SampleClass::kUnexplained && options_.abuffer_order == ABufferOrder::kZmin &&
            IntervalsOverlap(i, lists_.a[x], lists_.a[y])) {
          c = SampleClass::kPixelOrder;
        }
        worst = std::max(worst, c);
      }
    }
    return worst == SampleClass::kAgree ? SampleClass::kUnexplained : worst;
  }

 private:
  void Load(std::size_t i) {
    lists_.a.clear();
    lists_.t.clear();
    for (std::uint32_t j = a_.first[i]; j < a_.first[i + 1]; ++j) {
      lists_.a.push_back({a_.mesh_id[j], a_.prim_id[j]});
    }
    for (std::uint32_t j = t_.first[i]; j < t_.first[i + 1]; ++j) {
      lists_.t.push_back({t_.mesh_id[j], t_.prim_id[j]});
    }
  }

  // Approximated pixels: both lists cut in front of sample i's first merged
  // fragment (see Classify).
  void KeepFrontOfMerge(std::size_t i, glm::dvec2 s) {
    if (a_.merged_depth.empty()) return;
    std::size_t m = 0;
    while (m < lists_.a.size() && std::isnan(a_.merged_depth[a_.first[i] + m])) ++m;
    if (m == lists_.a.size()) return;
    const double limit = a_.merged_depth[a_.first[i] + m];
    const double tolerance = detail::DepthTieTolerance(options_.depth, limit);
    const bool reversed = options_.depth == DepthFormat::kF32Reversed;
    lists_.a.resize(m);
    std::vector<detail::Hit> kept;
    for (const detail::Hit& h : lists_.t) {
      const double d = cache_.WindowDepthAt(cache_.Get(h.mesh, h.prim), s);
      if (lists_.Paired(h, lists_.a) ||
          (reversed ? d > limit + tolerance : d < limit - tolerance)) {
        kept.push_back(h);
      }
    }
    lists_.t = std::move(kept);
  }

  // Where each of the A-buffer's entries sits in the truth's list.
  void Pair() {
    lists_.in_t.clear();
    for (const detail::Hit& h : lists_.a) {
      const auto at = std::find(lists_.t.begin(), lists_.t.end(), h);
      lists_.in_t.push_back(at == lists_.t.end() ? -1 : static_cast<int>(at - lists_.t.begin()));
    }
  }

  glm::dvec2 Position(std::size_t i) const {
    const std::size_t count = a_.pattern.offsets.size(), pixel = i / count;
    return glm::dvec2(static_cast<double>(pixel % a_.width),
                      static_cast<double>(pixel / a_.width)) +
           a_.pattern.offsets[i % count];
  }

  // A surface only one side sees (side 0: the A-buffer).
  SampleClass Alone(int side, const detail::Hit& h, glm::dvec2 s) {
    return side == 0 ? detail::ClassifyMismatch(cache_, options_, s, h, {})
                     : detail::ClassifyMismatch(cache_, options_, s, {}, h);
  }

  bool Opaque(const detail::Hit& h) const {
    return scene_.instances[h.mesh].material.opacity >= 1.0f;
  }

  // Whether h's plane lies behind `front`'s at s (exact window depths).
  bool Behind(const detail::Hit& h, const detail::Hit& front, glm::dvec2 s) {
    const double dh = cache_.WindowDepthAt(cache_.Get(h.mesh, h.prim), s);
    const double df = cache_.WindowDepthAt(cache_.Get(front.mesh, front.prim), s);
    if (!std::isfinite(dh) || !std::isfinite(df)) return false;
    return options_.depth == DepthFormat::kF32Reversed ? df > dh : df < dh;
  }

  // Whether the exact depths of x and y over the samples of sample i's pixel
  // where the A-buffer has them overlap (the zmin order's proof).
  bool IntervalsOverlap(std::size_t i, const detail::Hit& x, const detail::Hit& y) {
    const std::size_t count = a_.pattern.offsets.size(), first = i / count * count;
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    const detail::Hit hits[2] = {x, y};
    for (std::size_t k = first; k < first + count; ++k) {
      for (std::uint32_t j = a_.first[k]; j < a_.first[k + 1]; ++j) {
        for (int h = 0; h < 2; ++h) {
          if (a_.mesh_id[j] != hits[h].mesh || a_.prim_id[j] != hits[h].prim) continue;
          const double d =
              cache_.WindowDepthAt(cache_.Get(hits[h].mesh, hits[h].prim), Position(k));
          if (!std::isfinite(d)) continue;
          lo[h] = std::min(lo[h], d);
          hi[h] = std::max(hi[h], d);
        }
      }
    }
    return lo[0] <= hi[1] && lo[1] <= hi[0];
  }

  const SurfaceLists& a_;
  const SurfaceLists& t_;
  const scene::Scene& scene_;
  const RenderOptions& options_;
  detail::TriangleCache& cache_;
  SampleLists lists_;
};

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
  SampleClassifier classifier(a, t, scene, options, cache);
  for (std::size_t i = 0; i < n; ++i) {
    const bool differs = !SameList(a, t, i);
    const std::size_t pixel = i / count;
    if (differs) ++differing[pixel];
    const bool approximated = !a.approximated.empty() && a.approximated[pixel] != 0;
    if (differs) {
      out.approximated_samples += approximated ? 1 : 0;
      report.classes[i] = classifier.Classify(i, approximated);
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
        l.merged_depth.push_back(f.merged ? f.depth : std::nanf(""));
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
