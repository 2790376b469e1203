// VerifyABuffer: the A-buffer frame against the transparency truth. The truth
// traces every surface along each sample's ray (truth::TraceLayers), shades
// each layer exactly as the deferred shader shades a sample, composites and
// resolves it; compare/ then checks coverage per sample and colour per pixel.
#include <algorithm>
#include <cstdint>

#include "api/api.h"
#include "api/detail/lists.h"
#include "truth/truth.h"

namespace tessera::api {
namespace {

// Shaded colours of a list of surfaces (mesh, primitive, barycentrics): they
// are laid out as the samples of a Center-pattern buffer, kRowPx per row, and
// shaded by shade::Shade, so each gets exactly the colour a z-buffer sample
// on that surface would. Returns straight RGB (a covered sample's alpha is 1).
constexpr int kRowPx = 4096;

struct Surfaces {
  std::vector<std::uint32_t> mesh_id, prim_id;
  std::vector<float> b1, b2;
};

std::vector<glm::vec3> ShadeSurfaces(const Surfaces& in, const scene::Scene& scene,
                                     const shade::ShadeOptions& shading) {
  const std::size_t n = in.mesh_id.size();
  if (n == 0) return {};
  const int height = static_cast<int>((n + kRowPx - 1) / kRowPx);
  VisibilityBuffer buffer;
  buffer.Reset(kRowPx, height, SamplePattern::Center(), DepthFormat::kF32Reversed);
  std::copy(in.mesh_id.begin(), in.mesh_id.end(), buffer.mesh_id.begin());
  std::copy(in.prim_id.begin(), in.prim_id.end(), buffer.prim_id.begin());
  std::copy(in.b1.begin(), in.b1.end(), buffer.b1.begin());
  std::copy(in.b2.begin(), in.b2.end(), buffer.b2.begin());
  const Image image = shade::Shade(buffer, scene, shading);
  std::vector<glm::vec3> rgb(n);
  for (std::size_t j = 0; j < n; ++j) rgb[j] = glm::vec3(image.pixels[j]);
  return rgb;
}

double MaxChannel(const std::vector<glm::vec3>& colours) {
  double m = 0.0;
  for (const glm::vec3& c : colours) m = std::max({m, double(c.r), double(c.g), double(c.b)});
  return m;
}

// The truth's front-most surface per sample as a VisibilityBuffer, so that
// the error image and EXR writers read the A-buffer verification as any.
VisibilityBuffer FrontLayer(const truth::LayerBuffer& layers) {
  VisibilityBuffer v;
  v.Reset(layers.width, layers.height, layers.pattern, layers.depth_format);
  for (std::size_t i = 0; i < layers.num_samples(); ++i) {
    if (layers.first[i] == layers.first[i + 1]) continue;
    const std::uint32_t j = layers.first[i];
    v.depth[i] = layers.depth[j];
    v.mesh_id[i] = layers.mesh_id[j];
    v.prim_id[i] = layers.prim_id[j];
    v.b1[i] = layers.b1[j];
    v.b2[i] = layers.b2[j];
  }
  return v;
}

// The A-buffer's front-most fragment per sample, likewise.
VisibilityBuffer FrontFragment(const FragmentBuffer& b) {
  VisibilityBuffer v;
  v.Reset(b.width, b.height, b.pattern, b.depth_format);
  const int count = b.pattern.count();
  std::vector<std::uint32_t> order;
  for (std::size_t p = 0; p < b.num_pixels(); ++p) {
    for (int s = 0; s < count; ++s) {
      b.SampleOrder(p, s, order);
      if (order.empty()) continue;
      const Fragment& f = b.fragments[order.front()];
      const std::size_t i = p * count + s;
      v.depth[i] = f.depth;
      v.mesh_id[i] = f.mesh_id;
      v.prim_id[i] = f.prim_id;
      v.b1[i] = f.b1;
      v.b2[i] = f.b2;
    }
  }
  return v;
}

}  // namespace

compare::SurfaceLists detail::ListsOfLayers(const truth::LayerBuffer& layers) {
  compare::SurfaceLists l;
  l.width = layers.width;
  l.height = layers.height;
  l.pattern = layers.pattern;
  l.depth_format = layers.depth_format;
  l.first = layers.first;
  l.mesh_id = layers.mesh_id;
  l.prim_id = layers.prim_id;
  return l;
}

Verification VerifyABuffer(const scene::Scene& scene, const RenderOptions& options,
                           shade::Shading shading) {
  if (options.method != Method::kABuffer) {
    Fail("verify", "the A-buffer verification needs --method abuffer");
  }
  Verification v;
  v.raster = Renderer(options).Render(scene);
  if (!v.raster.fragments) Fail("verify", "the A-buffer frame has no fragment lists");
  const FragmentBuffer& fragments = *v.raster.fragments;
  const shade::ShadeOptions shade_options{shading, {}, options.threads};
  ABufferVerification a;
  a.shading = shading;
  truth::LayerBuffer layers;
  {
    ScopedTimer trace_timer(v.truth.stats, "frame");
    truth::Tracer tracer(scene, options, v.truth.stats);
    tracer.TraceLayers(PatternOf(options), (options.cull & kCullBackface) != 0, layers,
                       v.truth.stats);
    const std::vector<glm::vec3> rgb = ShadeSurfaces(
        {layers.mesh_id, layers.prim_id, layers.b1, layers.b2}, scene, shade_options);
    std::vector<glm::vec4> rgba(rgb.size());
    for (std::size_t j = 0; j < rgb.size(); ++j) {
      rgba[j] = glm::vec4(rgb[j], scene.instances[layers.mesh_id[j]].material.opacity);
    }
    a.truth_image = truth::CompositeLayers(layers, rgba);
    a.colour_max = MaxChannel(rgb);
  }
  v.truth.stats.counts["threads"] = ResolveThreads(options.threads);
  v.truth.visibility = FrontLayer(layers);
  ScopedTimer compare_timer(v.stats, "compare");
  a.abuffer_image = shade::ResolveFragments(fragments, scene, shade_options);
  Surfaces fragment_surfaces;
  for (const Fragment& f : fragments.fragments) {
    fragment_surfaces.mesh_id.push_back(f.mesh_id);
    fragment_surfaces.prim_id.push_back(f.prim_id);
    fragment_surfaces.b1.push_back(f.b1);
    fragment_surfaces.b2.push_back(f.b2);
  }
  a.colour_max = std::max(a.colour_max,
                          MaxChannel(ShadeSurfaces(fragment_surfaces, scene, shade_options)));
  // Constant colour per primitive: a surface has the same colour on both
  // sides, so only the samples whose lists differ can differ.
  a.colour_bound_applies = shading == shade::Shading::kNone ||
                           shading == shade::Shading::kAmbient ||
                           shading == shade::Shading::kFlat;
  a.report =
      compare::CompareABuffer(compare::ListsOfFragments(fragments), detail::ListsOfLayers(layers),
                              {&a.abuffer_image, &a.truth_image, a.colour_max}, scene, options);
  v.report = a.report.coverage;
  v.raster.visibility = FrontFragment(fragments);
  v.abuffer = std::move(a);
  return v;
}

}  // namespace tessera::api
