// Per-frame validation and bookkeeping shared by every engine: options and
// the sample pattern checked against the fixed-point range, the setup
// context, buffer allocation and the triangle counters, so that the reference
// and the tiled engine accept the same input and report the same numbers.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include <glm/glm.hpp>

#include "core/core.h"
#include "raster/detail/setup.h"
#include "scene/scene.h"

namespace tessera::raster::detail {

/// The scene's name in error messages ("scene" when it has no file).
std::string SceneWhere(const scene::Scene& scene);

/// Validates options, image size, pattern and camera (throws Error naming the
/// scene) and builds the setup constants of the frame.
SetupContext MakeSetupContext(const scene::Scene& scene, const RenderOptions& options,
                              const SamplePattern& pattern);

/// Projection · view of the frame for the options' depth format.
glm::dmat4 ViewProjection(const scene::Scene& scene, const RenderOptions& options);

/// Checks instance i (mesh index in range, index count a multiple of 3) and
/// returns its mesh; throws Error naming `where`.
const scene::Mesh& InstanceMesh(const scene::Scene& scene, std::size_t i,
                                const std::string& where);

/// Runs `fill` (which sizes per-sample buffers), turning std::bad_alloc into
/// an Error naming the scene and the buffer size.
void AllocateSampleBuffers(const scene::Scene& scene, std::size_t samples_per_pixel,
                           const std::function<void()>& fill);

/// Adds the triangle counters of the raster.h contract to stats.
void AddTriangleCounts(const SetupCounts& counts, std::int64_t input, Stats& stats);

/// Sums b into a.
void AccumulateCounts(SetupCounts& a, const SetupCounts& b);

}  // namespace tessera::raster::detail
