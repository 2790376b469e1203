// shade: colour from visibility. Reads a VisibilityBuffer and the scene's
// materials; knows nothing of how visibility was computed.
#pragma once

#include <optional>
#include <string_view>

#include "core/core.h"
#include "scene/scene.h"

namespace tessera::shade {

enum class Shading { kNone, kAmbient, kFlat };
std::optional<Shading> ParseShading(std::string_view text);
std::string_view ToString(Shading shading);

/// Shades every sample and resolves (box filter over the pixel's samples)
/// into a linear RGBA image. none: mesh-id false colour; ambient: I = ka·Ia
/// times the material colour; flat: one world-space face normal per triangle
/// lit by a directional light over the camera's shoulder plus ambient.
/// Uncovered samples are transparent black.
Image Shade(const VisibilityBuffer& buffer, const scene::Scene& scene, Shading shading);

}  // namespace tessera::shade
