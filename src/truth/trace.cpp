// Trace: one primary ray per sample, cast in 16-ray packets (rtcIntersect16,
// coherent context) by TBB tasks over 64×64-pixel tiles. Each ray writes only
// its own sample, so the buffer is identical for any thread count.
#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdint>

#include "truth/detail/tracer_impl.h"

namespace tessera::truth {
namespace {

constexpr int kTilePx = 64;
// A packet covers a 4×4 pixel block at one sample offset: neighbouring rays
// share most of their BVH path, which is what the coherent flag optimises.
constexpr int kBlockPx = 4;
constexpr int kPacket = kBlockPx * kBlockPx;
static_assert(kTilePx % kBlockPx == 0);

// What every tile task reads: the BVH, the ray frame and the near/far span.
struct TraceJob {
  RTCScene scene;
  const detail::RayFrame* frame;
  double near;
  double far;
  const SamplePattern* pattern;
  const std::vector<detail::Pieces>* pieces;  ///< geomID n + i: pieces of instance i
  const detail::GeometryView* views;
  detail::Cull cull;
  bool needs_filter;
  VisibilityBuffer* out;
};

// Writes one hit: geometry i < n is instance i itself; geometry n + i holds
// the pieces of instance i's split triangles, mapped back to the triangle
// (Embree's u, v are the weights of a piece's corners 1 and 2, and each
// corner knows its barycentrics in the original triangle).
void StoreHit(const TraceJob& job, std::size_t index, unsigned geom, unsigned prim, float u,
              float v, float t) {
  VisibilityBuffer& out = *job.out;
  const std::size_t n = job.pieces->size();
  if (geom < n) {
    out.mesh_id[index] = geom;
    out.prim_id[index] = prim;
    out.b1[index] = u;
    out.b2[index] = v;
  } else {
    const detail::Pieces& p = (*job.pieces)[geom - n];
    const glm::dvec2 b = (1.0 - double(u) - double(v)) * p.bary[3 * std::size_t{prim}] +
                         double(u) * p.bary[3 * std::size_t{prim} + 1] +
                         double(v) * p.bary[3 * std::size_t{prim} + 2];
    out.mesh_id[index] = static_cast<std::uint32_t>(geom - n);
    out.prim_id[index] = p.prim[prim];
    out.b1[index] = static_cast<float>(b.x);
    out.b2[index] = static_cast<float>(b.y);
  }
  // t is the view depth w because the direction's view-space z is -1.
  out.depth[index] =
      StoreDepth(out.depth_format, WindowDepth(out.depth_format, job.near, job.far, t));
}

void TracePacket(const TraceJob& job, detail::FilterContext& context, int bx, int by,
                 const glm::ivec2& end, int s) {
  const glm::dvec2 offset = job.pattern->offsets[s];
  const auto tnear = static_cast<float>(job.near);
  const auto tfar = static_cast<float>(job.far);
  alignas(64) int valid[kPacket];
  RTCRayHit16 packet;
  for (int k = 0; k < kPacket; ++k) {
    const int px = bx + k % kBlockPx;
    const int py = by + k / kBlockPx;
    valid[k] = (px < end.x && py < end.y) ? -1 : 0;
    const glm::dvec3 dir = valid[k]
                               ? detail::SampleDirection(*job.frame, glm::dvec2(px, py) + offset)
                               : glm::dvec3(0.0, 0.0, -1.0);
    packet.ray.org_x[k] = packet.ray.org_y[k] = packet.ray.org_z[k] = 0.0f;
    packet.ray.dir_x[k] = static_cast<float>(dir.x);
    packet.ray.dir_y[k] = static_cast<float>(dir.y);
    packet.ray.dir_z[k] = static_cast<float>(dir.z);
    packet.ray.tnear[k] = tnear;
    packet.ray.tfar[k] = tfar;
    packet.ray.time[k] = 0.0f;
    packet.ray.mask[k] = 0xFFFFFFFFu;
    packet.ray.id[k] = static_cast<unsigned>(k);
    packet.ray.flags[k] = 0;
    packet.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    packet.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  }
  rtcIntersect16(valid, job.scene, &context.base, &packet);
  for (int k = 0; k < kPacket; ++k) {
    if (!valid[k] || packet.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
    StoreHit(job, job.out->Index(bx + k % kBlockPx, by + k / kBlockPx, s), packet.hit.geomID[k],
             packet.hit.primID[k], packet.hit.u[k], packet.hit.v[k], packet.ray.tfar[k]);
  }
}

void TraceTile(const TraceJob& job, int tx, int ty) {
  detail::FilterContext context;
  rtcInitIntersectContext(&context.base);
  context.base.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  // Without culling and flagged triangles the filter would accept every hit.
  context.base.filter = job.needs_filter ? &detail::HitFilter : nullptr;
  context.geometries = job.views;
  context.cull = job.cull;
  const int x0 = tx * kTilePx;
  const int y0 = ty * kTilePx;
  const glm::ivec2 end(std::min(x0 + kTilePx, job.out->width),
                       std::min(y0 + kTilePx, job.out->height));
  for (int by = y0; by < end.y; by += kBlockPx) {
    for (int bx = x0; bx < end.x; bx += kBlockPx) {
      for (int s = 0; s < job.pattern->count(); ++s) TracePacket(job, context, bx, by, end, s);
    }
  }
}

}  // namespace

void Tracer::Trace(const SamplePattern& pattern, bool cull_backfaces, VisibilityBuffer& out,
                   Stats& stats) {
  Impl::ValidatePattern(pattern);
  ScopedTimer timer(stats, "truth.trace");
  const scene::Scene& scene = impl_->scene;
  out.Reset(scene.width, scene.height, pattern, impl_->options.depth);
  const detail::Cull cull = impl_->CullRule(cull_backfaces);
  const bool needs_filter = impl_->NeedsFilter(cull);
  const TraceJob job{impl_->rtc_scene.get(),
                     &impl_->frame,
                     scene.camera.near,
                     scene.camera.far,
                     &pattern,
                     &impl_->pieces,
                     impl_->views.data(),
                     cull,
                     needs_filter,
                     &out};
  const int tiles_x = (scene.width + kTilePx - 1) / kTilePx;
  const int tiles_y = (scene.height + kTilePx - 1) / kTilePx;
  impl_->arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range2d<int>(0, tiles_y, 1, 0, tiles_x, 1),
                      [&](const tbb::blocked_range2d<int>& r) {
                        for (int ty = r.rows().begin(); ty != r.rows().end(); ++ty) {
                          for (int tx = r.cols().begin(); tx != r.cols().end(); ++tx) {
                            TraceTile(job, tx, ty);
                          }
                        }
                      });
  });
  impl_->device.Check("tracing rays");
  stats.Add("truth.rays", static_cast<std::int64_t>(out.num_samples()));
}

}  // namespace tessera::truth
