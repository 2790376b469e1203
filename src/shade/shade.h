// shade: colour from visibility. Reads a VisibilityBuffer and the scene's
// materials; knows nothing of how visibility was computed.
#pragma once

#include <optional>
#include <string_view>

#include "core/core.h"
#include "scene/scene.h"

namespace tessera::shade {

enum class Shading { kNone, kAmbient, kFlat };
/// Parses "none", "ambient", "flat"; nullopt otherwise.
std::optional<Shading> ParseShading(std::string_view text);
std::string_view ToString(Shading shading);

/// Shades every covered sample and resolves each pixel with a box filter
/// (the mean over all its samples, uncovered ones counting as transparent
/// black) into a buffer.width × buffer.height linear RGBA image with
/// premultiplied alpha: k of n samples covered give alpha k/n. A covered
/// sample has alpha 1 (material opacity belongs to the A-buffer's resolve).
///   none:    a false colour per mesh id (Fibonacci hash of the id → hue).
///   ambient: I = ka·Ia with ka = Ia = 1, i.e. exactly the material colour.
///   flat:    Bouknight's constant shading: colour · (0.15 + 0.85·max(0, N·L))
///            with N the world-space face normal (model matrix applied, in
///            double) turned towards the eye, so both sides of open meshes
///            are lit, and L a directional light fixed to the camera, from
///            view-space (-0.4, 0.6, 1) normalised (above the left shoulder).
/// Deterministic. Throws Error when the buffer's arrays do not match its size
/// or a sample names a mesh, triangle or vertex the scene does not have.
Image Shade(const VisibilityBuffer& buffer, const scene::Scene& scene, Shading shading);

}  // namespace tessera::shade
