// Trace: one primary ray per sample, cast in 16-ray packets (rtcIntersect16,
// coherent context) by TBB tasks over 64×64-pixel tiles. Each ray writes only
// its own sample, so the buffer is identical for any thread count.
#include <algorithm>
#include <cstdint>

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

#include "truth/detail/tracer_impl.h"

namespace tessera::truth {
namespace {

constexpr int kTilePx = 64;
// A packet covers a 4×4 pixel block at one sample offset: neighbouring rays
// share most of their BVH path, which is what the coherent flag optimises.
constexpr int kBlockPx = 4;
constexpr int kPacket = kBlockPx * kBlockPx;
static_assert(kTilePx % kBlockPx == 0);

// Backface filter (context filter of rtcIntersect16). Embree's geometric
// normal is Ng = (v1 - v0) × (v2 - v0) of the vertices as stored, i.e. after
// the model matrix, so a mirroring model flips it exactly as it flips the
// rasterizer's screen-space signed area. A CCW-in-NDC front face has Ng
// pointing towards the eye, against the ray: dot(Ng, dir) < 0. Edge-on hits
// (dot = 0) have zero screen area, which the rasterizer never draws.
template <bool kCcwFront>
void BackfaceFilter(const RTCFilterFunctionNArguments* args) {
  const unsigned n = args->N;
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] == 0) continue;
    const float dot = RTCHitN_Ng_x(args->hit, n, i) * RTCRayN_dir_x(args->ray, n, i) +
                      RTCHitN_Ng_y(args->hit, n, i) * RTCRayN_dir_y(args->ray, n, i) +
                      RTCHitN_Ng_z(args->hit, n, i) * RTCRayN_dir_z(args->ray, n, i);
    const bool front = kCcwFront ? dot < 0.0f : dot > 0.0f;
    if (!front) args->valid[i] = 0;
  }
}

// What every tile task reads: the BVH, the ray frame and the near/far span.
struct TraceJob {
  RTCScene scene;
  const detail::RayFrame* frame;
  double near;
  double far;
  const SamplePattern* pattern;
  RTCFilterFunctionN filter;
  VisibilityBuffer* out;
};

void TracePacket(const TraceJob& job, RTCIntersectContext& context, int bx, int by,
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
    const glm::dvec3 dir =
        valid[k] ? detail::SampleDirection(*job.frame, glm::dvec2(px, py) + offset)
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
  context.filter = job.filter;
  rtcIntersect16(valid, job.scene, &context, &packet);

  VisibilityBuffer& out = *job.out;
  const DepthFormat format = out.depth_format;
  for (int k = 0; k < kPacket; ++k) {
    if (!valid[k] || packet.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
    const std::size_t i = out.Index(bx + k % kBlockPx, by + k / kBlockPx, s);
    out.mesh_id[i] = packet.hit.geomID[k];
    out.prim_id[i] = packet.hit.primID[k];
    // Embree's u, v are the barycentric weights of vertices 1 and 2.
    out.b1[i] = packet.hit.u[k];
    out.b2[i] = packet.hit.v[k];
    // t is the view depth w because the direction's view-space z is -1.
    out.depth[i] =
        StoreDepth(format, WindowDepth(format, job.near, job.far, packet.ray.tfar[k]));
  }
}

void TraceTile(const TraceJob& job, int tx, int ty) {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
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

void ValidatePattern(const SamplePattern& pattern) {
  if (pattern.offsets.empty()) Fail("truth", "the sample pattern has no samples");
  for (const glm::dvec2& o : pattern.offsets) {
    if (!(o.x >= 0.0 && o.x < 1.0 && o.y >= 0.0 && o.y < 1.0)) {
      Fail("truth", "sample offsets must lie in [0,1)²");
    }
  }
}

}  // namespace

void Tracer::Trace(const SamplePattern& pattern, bool cull_backfaces, VisibilityBuffer& out,
                   Stats& stats) {
  ValidatePattern(pattern);
  ScopedTimer timer(stats, "truth.trace");
  const scene::Scene& scene = impl_->scene;
  out.Reset(scene.width, scene.height, pattern, impl_->options.depth);
  RTCFilterFunctionN filter = nullptr;
  if (cull_backfaces) {
    filter = impl_->options.front_face == FrontFace::kCcw ? &BackfaceFilter<true>
                                                          : &BackfaceFilter<false>;
  }
  const TraceJob job{impl_->rtc_scene.get(), &impl_->frame, scene.camera.near,
                     scene.camera.far, &pattern, filter, &out};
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
