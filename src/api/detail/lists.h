// The truth's layers as the A-buffer comparison reads them: one conversion
// for Verify and the tests that call CompareABuffer themselves.
#pragma once

#include "compare/compare.h"
#include "truth/truth.h"

namespace tessera::api::detail {

/// The surface lists (ids per layer, CSR by sample) of traced layers.
compare::SurfaceLists ListsOfLayers(const truth::LayerBuffer& layers);

}  // namespace tessera::api::detail
