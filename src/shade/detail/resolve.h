// Internals of the A-buffer resolve (resolve.cpp) shared with its oracle
// (detail/resolve_reference.cpp), which the tests compare it with bit for bit.
#pragma once

#include "core/core.h"
#include "scene/scene.h"
#include "shade/shade.h"

namespace tessera::shade::detail {

/// Throws Error unless the buffer's sizes, pattern and offsets describe
/// width × height pixel lists of its fragments (first[0] = 0, ascending,
/// first[pixels] = fragments.size(), 1..64 coverage samples).
void ValidateFragmentLayout(const FragmentBuffer& buffer);

/// The plain resolve that ResolveFragments must match bit for bit (the test
/// oracle, not for frames): every fragment shaded by Shade as one sample of
/// a one-row visibility buffer, then per sample of every pixel the "over"
/// of its covering fragments, front to back, averaged by the box filter.
Image ResolveFragmentsReference(const FragmentBuffer& buffer, const scene::Scene& scene,
                                const ShadeOptions& options);

}  // namespace tessera::shade::detail
