// State of a Tracer: the Embree device, the per-instance camera-relative
// vertex copies and precision pieces, the committed BVH, and the task arena
// that bounds both the BVH build and the trace to options.threads.
#pragma once

#include <tbb/task_arena.h>

#include <vector>

#include "core/core.h"
#include "scene/scene.h"
#include "truth/detail/camera_rays.h"
#include "truth/detail/embree_handles.h"
#include "truth/detail/filter.h"
#include "truth/detail/split.h"
#include "truth/truth.h"

namespace tessera::truth {

struct Tracer::Impl {
  Impl(const scene::Scene& scene, const RenderOptions& options);

  /// Instance `i`'s triangles are Embree geometry i; the pieces that replace
  /// its split triangles are geometry PiecesGeometry(i).
  unsigned PiecesGeometry(std::size_t instance) const {
    return static_cast<unsigned>(scene.instances.size() + instance);
  }

  // Adds one Embree triangle geometry over shared buffers under `id`.
  void AttachTriangles(unsigned id, const float* xyz, std::size_t num_vertices,
                       const std::uint32_t* indices, std::size_t num_triangles);
  // Adds instance i's triangles and its pieces, and their filter views.
  void AttachInstance(std::size_t i);

  /// Rays start inside their pixel: every offset in [0,1)², at least one.
  static void ValidatePattern(const SamplePattern& pattern) {
    if (pattern.offsets.empty()) Fail("truth", "the sample pattern has no samples");
    for (const glm::dvec2& o : pattern.offsets) {
      if (!(o.x >= 0.0 && o.x < 1.0 && o.y >= 0.0 && o.y < 1.0)) {
        Fail("truth", "sample offsets must lie in [0,1)²");
      }
    }
  }
  /// The filter's facing rule: keep the options' front faces when culling.
  detail::Cull CullRule(bool cull_backfaces) const {
    if (!cull_backfaces) return detail::Cull::kNone;
    return options.front_face == FrontFace::kCcw ? detail::Cull::kKeepCcw
                                                 : detail::Cull::kKeepCw;
  }
  /// Rays need the intersection filter to cull or when any geometry has
  /// replaced (split) or recheck triangles.
  bool NeedsFilter(detail::Cull cull) const {
    bool needs = cull != detail::Cull::kNone;
    for (const detail::GeometryView& v : views) needs = needs || v.any_flags();
    return needs;
  }

  const scene::Scene& scene;
  RenderOptions options;
  detail::RayFrame frame;
  tbb::task_arena arena;
  detail::Device device;
  // Buffers the BVH reads, declared before rtc_scene so that the BVH is
  // released first: one interleaved float3 copy per instance (build.cpp)
  // and the instance's precision pieces (split.h).
  std::vector<std::vector<float>> vertices;
  std::vector<detail::Pieces> pieces;
  std::vector<detail::GeometryView> views;  ///< per geomID, read by the filter
  detail::SceneHandle rtc_scene;
};

}  // namespace tessera::truth
