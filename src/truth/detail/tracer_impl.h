// State of a Tracer: the Embree device, the per-instance camera-relative
// vertex copies and the committed BVH, plus the task arena that bounds both
// the BVH build and the trace to options.threads.
#pragma once

#include <vector>

#include <tbb/task_arena.h>

#include "core/core.h"
#include "scene/scene.h"
#include "truth/detail/camera_rays.h"
#include "truth/detail/embree_handles.h"
#include "truth/truth.h"

namespace tessera::truth {

struct Tracer::Impl {
  Impl(const scene::Scene& scene, const RenderOptions& options);

  const scene::Scene& scene;
  RenderOptions options;
  detail::RayFrame frame;
  tbb::task_arena arena;
  detail::Device device;
  // One interleaved float3 copy per instance (see build.cpp). Declared before
  // rtc_scene so that the BVH, which reads them, is released first.
  std::vector<std::vector<float>> vertices;
  detail::SceneHandle rtc_scene;
};

}  // namespace tessera::truth
