// truth: ground-truth visibility by Embree ray casting. One ray per sample,
// through exactly the sample positions the rasterizer uses, spanning exactly
// the near and far planes, written into the same VisibilityBuffer type.
// This is the only module that includes Embree.
#pragma once

#include <memory>

#include "core/core.h"
#include "scene/scene.h"

namespace tessera::truth {

/// Owns an Embree device and the scene's BVH. Construction builds the BVH
/// (timed as truth.build) over camera-relative copies of every instance,
/// sharing the meshes' index buffers: `scene` must outlive the Tracer. Trace
/// casts rays (timed as truth.trace, counted as truth.rays). Both run in the
/// Tracer's task arena of options.threads. See docs/verification.md.
class Tracer {
 public:
  /// Validates the scene (Error naming the problem) and builds the BVH;
  /// options.robust_truth selects RTC_SCENE_FLAG_ROBUST, options.depth the
  /// stored depth format, options.front_face the winding of the backface rule.
  Tracer(const scene::Scene& scene, const RenderOptions& options, Stats& stats);
  ~Tracer();
  Tracer(const Tracer&) = delete;
  Tracer& operator=(const Tracer&) = delete;

  /// Traces every sample of a width × height image (the scene's size) into
  /// `out`, reset first. Depth is stored in options.depth's format.
  /// `cull_backfaces` overrides whether the backface filter applies, so one
  /// BVH serves both the culled and the unculled truth.
  void Trace(const SamplePattern& pattern, bool cull_backfaces, VisibilityBuffer& out,
             Stats& stats);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tessera::truth
