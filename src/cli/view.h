// view internals: what `tessera view` draws besides SDL. The orbit camera, the
// conversion of a shaded frame to display pixels, the overlay's bitmap font
// and the screenshot writer. Used by view.cpp only; nothing here opens a window.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string_view>
#include <vector>

#include "core/core.h"
#include "scene/scene.h"

namespace tessera::cli::view {

/// Display pixels, 0xAARRGGBB (SDL_PIXELFORMAT_ARGB8888), rows top to bottom.
struct Canvas {
  int width = 0;
  int height = 0;
  std::vector<std::uint32_t> pixels;
};

/// The eye on a sphere around the scene camera's target: yaw about world +y,
/// pitch above the horizontal plane (radians), distance to the target.
struct Orbit {
  double yaw = 0.0;
  double pitch = 0.0;
  double distance = 1.0;
};
Orbit OrbitOf(const scene::Camera& camera);
/// `base` with its eye moved to `orbit` (target, up, fov, near and far kept).
/// Pitch is clamped to ±89° so the view direction never becomes parallel to up.
scene::Camera CameraAt(const Orbit& orbit, const scene::Camera& base);

/// The 8-bit sRGB level of a linear value as io's WritePng quantizes it:
/// level k wins from the linear value whose encoding is (k - 1/2)/255 on
/// (round to nearest on the encoded curve), i.e. the level is the number of
/// the 255 thresholds at or below the value (NaN: 255).
class SrgbEncoder {
 public:
  SrgbEncoder();
  std::uint32_t Level(double linear) const;
  /// thresholds()[k - 1]: the linear value from which level k wins.
  const std::array<double, 255>& thresholds() const { return thresholds_; }

 private:
  static constexpr int kCells = 4096;
  std::array<double, 255> thresholds_{};
  std::array<std::uint8_t, kCells> cell_level_{};
};

/// The shaded frame (linear, premultiplied RGBA) over a dark background,
/// encoded with the exact sRGB transfer function, into `canvas` (resized).
void ToCanvas(const Image& image, Canvas& canvas);

/// Glyph cell of the overlay font: 5×7 pixels plus one column and row of gap.
inline constexpr int kGlyphWidth = 6;
inline constexpr int kGlyphHeight = 8;
/// Draws `text` (ASCII; letters shown as capitals, unknown characters as '?')
/// with its top-left corner at (x, y), each font pixel a scale × scale square,
/// clipped to the canvas.
void DrawText(Canvas& canvas, int x, int y, int scale, std::string_view text,
              std::uint32_t color);
/// Darkens rows [0, rows) so the overlay reads on any frame.
void DarkenStrip(Canvas& canvas, int rows);

/// Writes the canvas as an opaque 8-bit sRGB PNG (io::WritePng, atomically);
/// the bytes are the canvas's exactly.
void WriteScreenshot(const std::filesystem::path& path, const Canvas& canvas);

}  // namespace tessera::cli::view
