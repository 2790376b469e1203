// The oracle of the A-buffer resolve (detail/resolve.h): every fragment is
// shaded once by Shade itself (the fragments laid out as a one-row
// VisibilityBuffer, one "pixel" per fragment), then each sample of each pixel
// composites its fragments front to back and the samples are averaged. Plain
// on purpose: ResolveFragments must give exactly this image.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <string>
#include <vector>

#include "shade/detail/resolve.h"

namespace tessera::shade::detail {
namespace {

constexpr std::string_view kWhere = "resolve";

void ValidateFragments(const FragmentBuffer& b) {
  ValidateFragmentLayout(b);
  for (std::size_t i = 0; i < b.fragments.size(); ++i) {
    const float a = b.fragments[i].alpha;
    if (!(a >= 0.0f && a <= 1.0f)) {
      Fail(kWhere,
           "fragment " + std::to_string(i) + " has alpha " + std::to_string(a) + " outside [0, 1]");
    }
  }
}

// The fragments as a one-row visibility buffer, so that Shade colours each.
VisibilityBuffer FragmentsAsSamples(const FragmentBuffer& b) {
  VisibilityBuffer v;
  v.Reset(static_cast<int>(b.fragments.size()), 1, SamplePattern::Center(), b.depth_format);
  for (std::size_t i = 0; i < b.fragments.size(); ++i) {
    const Fragment& f = b.fragments[i];
    v.depth[i] = f.depth;
    v.mesh_id[i] = f.mesh_id;
    v.prim_id[i] = f.prim_id;
    v.b1[i] = f.b1;
    v.b2[i] = f.b2;
  }
  return v;
}

// Front-to-back "over" per sample (Porter and Duff 1984), averaged by the
// box filter: premultiplied RGBA, alpha = mean coverage-weighted opacity.
glm::vec4 ResolvePixel(const FragmentBuffer& b, const std::vector<glm::vec4>& colours,
                       std::size_t pixel) {
  const int n = b.pattern.count();
  glm::dvec4 sum(0.0);
  std::vector<std::uint32_t> order;  // the sample's fragments, in its composite order
  for (int s = 0; s < n; ++s) {
    glm::dvec3 c(0.0);
    double transmit = 1.0;
    b.SampleOrder(pixel, s, order);
    for (std::size_t k = 0; k < order.size() && transmit > 0.0; ++k) {
      const std::uint32_t i = order[k];
      const Fragment& f = b.fragments[i];
      const double a = f.alpha;
      c += transmit * a * glm::dvec3(colours[i]);
      transmit *= 1.0 - a;
    }
    sum += glm::dvec4(c, 1.0 - transmit);
  }
  return glm::vec4(sum / static_cast<double>(n));
}

}  // namespace

Image ResolveFragmentsReference(const FragmentBuffer& buffer, const scene::Scene& scene,
                                const ShadeOptions& options) {
  if (options.threads < 0) Fail(kWhere, "threads must be 0 (all) or positive");
  ValidateFragments(buffer);
  std::vector<glm::vec4> colours;
  if (!buffer.fragments.empty()) {
    colours = Shade(FragmentsAsSamples(buffer), scene, options).pixels;
  }
  Image image{buffer.width, buffer.height, {}};
  image.pixels.resize(buffer.num_pixels());
  const int threads = ResolveThreads(options.threads);
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, buffer.height, 8),
                      [&](const tbb::blocked_range<int>& rows) {
                        for (int y = rows.begin(); y < rows.end(); ++y) {
                          for (int x = 0; x < buffer.width; ++x) {
                            const std::size_t p = buffer.PixelIndex(x, y);
                            image.pixels[p] = ResolvePixel(buffer, colours, p);
                          }
                        }
                      });
  });
  return image;
}

}  // namespace tessera::shade::detail
