// Verification of hidden-line removal (docs/visibility.md): the edge samples
// of every visible and hidden piece checked against Embree truth.
#pragma once

#include "api/api.h"

namespace tessera::api::detail {

/// Verify for Method::kHiddenLine: `raster` is the edge image, `truth` the
/// ray-cast surfaces, `report` classifies every sample a piece covers
/// (visible pieces must not be hidden in truth, hidden ones must be).
Verification VerifyHiddenLine(const scene::Scene& scene, const RenderOptions& options);

}  // namespace tessera::api::detail
