// TraceLayers: the transparency truth. One ray per sample, as in Trace, but an
// intersection filter records every hit and rejects it, so Embree's traversal
// goes on to tfar and reports every surface the ray crosses; the records are
// then sorted front to back and cut at the first opaque surface.
// CompositeLayers composites them per sample and resolves pixels.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <tuple>
#include <type_traits>

#include "truth/detail/tracer_impl.h"

namespace tessera::truth {
namespace {

// Rows per task: a band of whole rows owns a contiguous run of samples in
// VisibilityBuffer order, so bands are concatenated in order without a
// second pass. 4 rows of 1080p are ~7700 rays per task.
constexpr int kBandRows = 4;

// One hit as the filter sees it, already mapped to the scene's triangle.
struct Record {
  float t;
  std::uint32_t mesh;
  std::uint32_t prim;
  float b1;
  float b2;
};

// The intersect context of a layer trace. `filter` comes first so that the
// trace's HitFilter, which casts the context to FilterContext, reads it; it
// is in turn standard-layout with the Embree context first.
struct LayerContext {
  detail::FilterContext filter;
  const std::vector<detail::Pieces>* pieces = nullptr;
  std::vector<Record>* records = nullptr;
  bool needs_filter = false;
};
static_assert(std::is_standard_layout_v<LayerContext>);

// Geometry i < n is instance i; geometry n + i holds instance i's pieces,
// whose corners know their barycentrics in the original triangle (as in
// trace.cpp's StoreHit).
Record MapHit(const std::vector<detail::Pieces>& pieces, unsigned geom, unsigned prim, float u,
              float v, float t) {
  const std::size_t n = pieces.size();
  if (geom < n) return {t, geom, prim, u, v};
  const detail::Pieces& p = pieces[geom - n];
  const std::size_t k = 3 * std::size_t{prim};
  const glm::dvec2 b = (1.0 - double(u) - double(v)) * p.bary[k] + double(u) * p.bary[k + 1] +
                       double(v) * p.bary[k + 2];
  return {t, static_cast<std::uint32_t>(geom - n), p.prim[prim], static_cast<float>(b.x),
          static_cast<float>(b.y)};
}

// Records every hit that survives the trace's own filter (replaced
// triangles, backface rule, double re-check) and rejects it. While a filter
// runs, the ray's tfar holds the candidate hit's distance.
void CollectHits(const RTCFilterFunctionNArguments* args) {
  const auto* context = reinterpret_cast<const LayerContext*>(args->context);
  if (context->needs_filter) detail::HitFilter(args);
  const unsigned n = args->N;
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] == 0) continue;
    context->records->push_back(MapHit(*context->pieces, RTCHitN_geomID(args->hit, n, i),
                                       RTCHitN_primID(args->hit, n, i),
                                       RTCHitN_u(args->hit, n, i), RTCHitN_v(args->hit, n, i),
                                       RTCRayN_tfar(args->ray, n, i)));
    args->valid[i] = 0;
  }
}

// What every band task reads.
struct LayerJob {
  RTCScene scene;
  const detail::RayFrame* frame;
  double near;
  double far;
  const SamplePattern* pattern;
  const std::vector<detail::Pieces>* pieces;
  const detail::GeometryView* views;
  const std::vector<std::uint8_t>* opaque;  ///< per instance: opacity >= 1
  detail::Cull cull;
  bool needs_filter;
  DepthFormat format;
  const scene::Scene* source;  ///< the scene, for its meshes' corners
};

const scene::Mesh& MeshOf(const scene::Scene& scene, std::uint32_t instance) {
  return scene.meshes[scene.instances[instance].mesh];
}

// A band's share of the output: per-sample counts and the entries in order.
struct Band {
  std::vector<std::uint32_t> counts;
  std::vector<Record> entries;
  std::int64_t truncated = 0;
};

// Two hits of one mesh this close in t, on triangles that share a corner,
// at that corner, are one crossing of its surface: a ray through a shared
// edge or vertex meets every triangle there, at t equal up to the float
// error of each hit (a few 2^-24 of the vertex distance, <= 2.6·t after
// splitting: docs/verification.md), and the rasterizer's fill rule gives
// such a sample to exactly one of them. 2^-18·t is above that error and far
// below the gap between two real crossings of a surface except within a
// hair of its silhouette, where either answer is an edge. Two triangles
// that share no corner, or that a ray meets away from the corner they
// share, are two surfaces however close (the folds of a scan, triangles of
// a soup that cross, two layers of one mesh that cross at a shared vertex).
constexpr float kSameCrossing = 1.0f / (1 << 18);

// The barycentric weight a hit may give a corner and still be on the
// triangle's boundary away from it: on an edge the opposite corner's
// weight is 0 up to the float error of the hit (a few 2^-24).
constexpr float kOnBoundary = 1.0f / (1 << 18);

// Weights of a record's hit, corner by corner (b0 = 1 - b1 - b2).
std::array<float, 3> Weights(const Record& r) { return {1.0f - r.b1 - r.b2, r.b1, r.b2}; }

// Whether hits e and r, of triangles of mesh m, are one crossing of the
// mesh's surface through a corner they share: an index, or a position (a
// mesh may repeat a vertex, e.g. to split its normals), and on each
// triangle the hit gives its other corners no weight (it lies on the edge
// or at the vertex they share). The mesh's own triangles: the truth may have
// split them into pieces, whose hits carry the original's barycentrics.
bool OneCrossing(const scene::Mesh& m, const Record& e, const Record& r) {
  bool shared_e[3] = {false, false, false}, shared_r[3] = {false, false, false};
  bool any = false;
  for (int k = 0; k < 3; ++k) {
    const std::uint32_t i = m.indices[3 * std::size_t{e.prim} + k];
    for (int l = 0; l < 3; ++l) {
      const std::uint32_t j = m.indices[3 * std::size_t{r.prim} + l];
      if (i == j || (m.x[i] == m.x[j] && m.y[i] == m.y[j] && m.z[i] == m.z[j])) {
        shared_e[k] = shared_r[l] = any = true;
      }
    }
  }
  if (!any) return false;
  const std::array<float, 3> we = Weights(e), wr = Weights(r);
  for (int k = 0; k < 3; ++k) {
    if ((!shared_e[k] && we[k] > kOnBoundary) || (!shared_r[k] && wr[k] > kOnBoundary)) {
      return false;
    }
  }
  return true;
}

// Sorts one ray's records front to back (ties by mesh, then primitive: the
// order Embree found them in depends on the BVH), keeps one record per
// crossing of a surface (spatial splits of the high-quality build may also
// report a primitive twice) and cuts the list after its first opaque
// surface. Returns the number kept.
std::uint32_t KeepLayers(std::vector<Record>& records, const LayerJob& job, Band& band) {
  const std::vector<std::uint8_t>& opaque = *job.opaque;
  std::sort(records.begin(), records.end(), [](const Record& a, const Record& b) {
    return std::tie(a.t, a.mesh, a.prim) < std::tie(b.t, b.mesh, b.prim);
  });
  const std::size_t start = band.entries.size();
  for (const Record& r : records) {
    const bool repeat =
        std::any_of(band.entries.begin() + static_cast<std::ptrdiff_t>(start), band.entries.end(),
                    [&](const Record& e) {
                      return e.mesh == r.mesh &&
                             (e.prim == r.prim || (r.t - e.t <= kSameCrossing * r.t &&
                                                   OneCrossing(MeshOf(*job.source, r.mesh), e, r)));
                    });
    if (repeat) continue;
    if (band.entries.size() - start == static_cast<std::size_t>(LayerBuffer::kMaxLayers)) {
      ++band.truncated;
      break;
    }
    band.entries.push_back(r);
    if (opaque[r.mesh] != 0) break;
  }
  return static_cast<std::uint32_t>(band.entries.size() - start);
}

void TraceBand(const LayerJob& job, int y0, int y1, int width, Band& band) {
  std::vector<Record> records;
  LayerContext context;
  rtcInitIntersectContext(&context.filter.base);
  context.filter.base.filter = &CollectHits;
  context.filter.geometries = job.views;
  context.filter.cull = job.cull;
  context.pieces = job.pieces;
  context.records = &records;
  context.needs_filter = job.needs_filter;
  const int count = job.pattern->count();
  band.counts.reserve(static_cast<std::size_t>(y1 - y0) * width * count);
  for (int y = y0; y < y1; ++y) {
    for (int x = 0; x < width; ++x) {
      for (int s = 0; s < count; ++s) {
        const glm::dvec3 dir =
            detail::SampleDirection(*job.frame, glm::dvec2(x, y) + job.pattern->offsets[s]);
        RTCRayHit ray{};
        ray.ray.dir_x = static_cast<float>(dir.x);
        ray.ray.dir_y = static_cast<float>(dir.y);
        ray.ray.dir_z = static_cast<float>(dir.z);
        ray.ray.tnear = static_cast<float>(job.near);
        ray.ray.tfar = static_cast<float>(job.far);
        ray.ray.mask = 0xFFFFFFFFu;
        ray.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        ray.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        records.clear();
        rtcIntersect1(job.scene, &context.filter.base, &ray);
        band.counts.push_back(KeepLayers(records, job, band));
      }
    }
  }
}

// Concatenates the bands, in order, into `out`.
void Gather(const LayerJob& job, const std::vector<Band>& bands, LayerBuffer& out) {
  std::size_t total = 0;
  for (const Band& b : bands) total += b.entries.size();
  out.first.clear();
  out.first.reserve(static_cast<std::size_t>(out.width) * out.height * job.pattern->count() + 1);
  out.first.push_back(0);
  for (auto* v : {&out.t, &out.depth, &out.b1, &out.b2}) v->reserve(total);
  for (auto* v : {&out.mesh_id, &out.prim_id}) v->reserve(total);
  for (const Band& b : bands) {
    for (const std::uint32_t c : b.counts) out.first.push_back(out.first.back() + c);
    for (const Record& r : b.entries) {
      out.t.push_back(r.t);
      out.depth.push_back(
          StoreDepth(job.format, WindowDepth(job.format, job.near, job.far, double(r.t))));
      out.mesh_id.push_back(r.mesh);
      out.prim_id.push_back(r.prim);
      out.b1.push_back(r.b1);
      out.b2.push_back(r.b2);
    }
    out.truncated_samples += b.truncated;
  }
}

}  // namespace

void Tracer::TraceLayers(const SamplePattern& pattern, bool cull_backfaces, LayerBuffer& out,
                         Stats& stats) {
  Impl::ValidatePattern(pattern);
  ScopedTimer timer(stats, "truth.layers");
  const scene::Scene& scene = impl_->scene;
  out = LayerBuffer{};
  out.width = scene.width;
  out.height = scene.height;
  out.pattern = pattern;
  out.depth_format = impl_->options.depth;
  std::vector<std::uint8_t> opaque(scene.instances.size());
  for (std::size_t i = 0; i < opaque.size(); ++i) {
    opaque[i] = scene.instances[i].material.opacity >= 1.0f ? 1 : 0;
  }
  const detail::Cull cull = impl_->CullRule(cull_backfaces);
  const bool needs_filter = impl_->NeedsFilter(cull);
  const LayerJob job{impl_->rtc_scene.get(), &impl_->frame,    scene.camera.near,
                     scene.camera.far,       &pattern,         &impl_->pieces,
                     impl_->views.data(),    &opaque,          cull,
                     needs_filter,           out.depth_format, &scene};
  std::vector<Band> bands(static_cast<std::size_t>((scene.height + kBandRows - 1) / kBandRows));
  impl_->arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, bands.size()),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t b = r.begin(); b != r.end(); ++b) {
                          const int y0 = static_cast<int>(b) * kBandRows;
                          TraceBand(job, y0, std::min(y0 + kBandRows, scene.height), scene.width,
                                    bands[b]);
                        }
                      });
  });
  impl_->device.Check("tracing layer rays");
  Gather(job, bands, out);
  stats.Add("truth.rays", static_cast<std::int64_t>(out.num_samples()));
  stats.Add("truth.layers", static_cast<std::int64_t>(out.num_layers()));
  stats.Add("truth.layers_truncated", out.truncated_samples);
}

Image CompositeLayers(const LayerBuffer& layers, const std::vector<glm::vec4>& layer_rgba) {
  if (layer_rgba.size() != layers.num_layers()) {
    Fail("truth", "compositing " + std::to_string(layers.num_layers()) + " layers needs as many "
                  "colours but " + std::to_string(layer_rgba.size()) + " were given");
  }
  const std::size_t count = layers.pattern.offsets.size();
  if (count == 0 || layers.num_samples() != static_cast<std::size_t>(layers.width) *
                                                layers.height * count) {
    Fail("truth", "the layer buffer's offsets do not match its size");
  }
  Image image;
  image.width = layers.width;
  image.height = layers.height;
  image.pixels.assign(static_cast<std::size_t>(layers.width) * layers.height, glm::vec4(0.0f));
  for (std::size_t pixel = 0; pixel < image.pixels.size(); ++pixel) {
    glm::dvec4 sum(0.0);
    for (std::size_t i = pixel * count; i < (pixel + 1) * count; ++i) {
      // Front to back: each layer adds its colour through the transmittance
      // of the layers in front of it (Porter & Duff 1984, "over").
      double transmittance = 1.0;
      glm::dvec3 colour(0.0);
      for (std::uint32_t j = layers.first[i]; j < layers.first[i + 1]; ++j) {
        const glm::dvec4 c(layer_rgba[j]);
        colour += transmittance * c.a * glm::dvec3(c);
        transmittance *= 1.0 - c.a;
      }
      sum += glm::dvec4(colour, 1.0 - transmittance);
    }
    image.pixels[pixel] = glm::vec4(sum / static_cast<double>(count));
  }
  return image;
}

}  // namespace tessera::truth
