// view: the orbit camera, display pixels and screenshots of `tessera view`.
// Display colour uses the exact sRGB curve of io's PNG writer, so a screenshot
// of a frame shows the same levels `tessera render -o X.png` would.
#include <algorithm>
#include <array>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "cli/view.h"
#include "io/io.h"

namespace tessera::cli::view {

namespace {

constexpr double kPi = 3.14159265358979323846;
/// ±89°: keeps the view direction 1° away from the up vector, far from the
/// degenerate (parallel) case ValidateCamera rejects.
constexpr double kMaxPitch = 89.0 * kPi / 180.0;
/// Linear background behind uncovered samples: dark grey, so that black
/// faces (unlit, or "none" colours near black) still show their silhouette.
constexpr float kBackground = 0.02f;

/// sRGB decode (encoded → linear) of IEC 61966-2-1, in double.
double DecodeSrgb(double encoded) {
  if (encoded <= 0.04045) return encoded / 12.92;
  return std::pow((encoded + 0.055) / 1.055, 2.4);
}

}  // namespace

// A table over kCells cells of [0, 1] gives the level at a cell's start; the
// thresholds are at least 3e-4 apart, more than a cell (2.4e-4), so the scan
// passes at most two more within the cell.
SrgbEncoder::SrgbEncoder() {
  for (int k = 1; k < 256; ++k) thresholds_[k - 1] = DecodeSrgb((k - 0.5) / 255.0);
  for (int i = 0; i < kCells; ++i) {
    const double start = static_cast<double>(i) / kCells;
    cell_level_[i] = static_cast<std::uint8_t>(
        std::upper_bound(thresholds_.begin(), thresholds_.end(), start) - thresholds_.begin());
  }
}

std::uint32_t SrgbEncoder::Level(double linear) const {
  if (!(linear >= 0.0)) return std::isnan(linear) ? 255 : 0;  // as a search of the thresholds
  if (linear >= 1.0) return 255;
  std::uint32_t level = cell_level_[static_cast<int>(linear * kCells)];
  while (level < 255 && thresholds_[level] <= linear) ++level;
  return level;
}

namespace {

/// One shaded pixel over the background, as the display shows it.
std::uint32_t DisplayPixel(const glm::vec4& p, const SrgbEncoder& encoder) {
  // Premultiplied "over": colour + (1 - alpha) · background.
  const float rest = (1.0f - std::clamp(p.a, 0.0f, 1.0f)) * kBackground;
  std::uint32_t argb = 0xFF000000u;
  for (int c = 0; c < 3; ++c) {
    argb |= encoder.Level(static_cast<double>(p[c] + rest)) << (16 - 8 * c);
  }
  return argb;
}

}  // namespace

Orbit OrbitOf(const scene::Camera& camera) {
  const glm::dvec3 d = camera.eye - camera.target;
  Orbit orbit;
  orbit.distance = glm::length(d);
  orbit.yaw = std::atan2(d.x, d.z);
  orbit.pitch = std::asin(std::clamp(d.y / orbit.distance, -1.0, 1.0));
  return orbit;
}

scene::Camera CameraAt(const Orbit& orbit, const scene::Camera& base) {
  const double pitch = std::clamp(orbit.pitch, -kMaxPitch, kMaxPitch);
  const glm::dvec3 d(std::cos(pitch) * std::sin(orbit.yaw), std::sin(pitch),
                     std::cos(pitch) * std::cos(orbit.yaw));
  scene::Camera camera = base;
  camera.eye = base.target + orbit.distance * d;
  camera.up = glm::dvec3(0.0, 1.0, 0.0);
  return camera;
}

void ToCanvas(const Image& image, Canvas& canvas) {
  static_assert(sizeof(std::uint32_t) == 4);
  const SrgbEncoder encoder;
  canvas.width = image.width;
  canvas.height = image.height;
  canvas.pixels.resize(image.pixels.size());
  // Each pixel on its own, so rows in parallel give the same bytes; a third
  // of a 720p frame's time on one core otherwise. A pixel equal to the one
  // before (the background, a flat-shaded face) takes its value.
  const auto convert = [&](const tbb::blocked_range<std::size_t>& r) {
    glm::vec4 last = image.pixels[r.begin()];
    std::uint32_t last_argb = DisplayPixel(last, encoder);
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      const glm::vec4& p = image.pixels[i];
      if (p != last) {
        last = p;
        last_argb = DisplayPixel(p, encoder);
      }
      canvas.pixels[i] = last_argb;
    }
  };
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, image.pixels.size(), 16384), convert);
}

void DarkenStrip(Canvas& canvas, int rows) {
  const std::size_t end =
      static_cast<std::size_t>(std::clamp(rows, 0, canvas.height)) * canvas.width;
  // Halve every channel (shift, then clear the bit each channel got from its
  // neighbour) and keep alpha opaque.
  for (std::size_t i = 0; i < end; ++i) {
    canvas.pixels[i] = ((canvas.pixels[i] >> 1) & 0x007F7F7Fu) | 0xFF000000u;
  }
}

void WriteScreenshot(const std::filesystem::path& path, const Canvas& canvas) {
  // Levels → linear floats that io's encoder maps back to the same levels:
  // the decoded value of level k encodes to within 1e-6 of k/255, far inside
  // the ±1/2 rounding interval.
  std::array<float, 256> linear{};
  for (int k = 0; k < 256; ++k) linear[k] = static_cast<float>(DecodeSrgb(k / 255.0));
  Image image;
  image.width = canvas.width;
  image.height = canvas.height;
  image.pixels.resize(canvas.pixels.size());
  for (std::size_t i = 0; i < canvas.pixels.size(); ++i) {
    const std::uint32_t p = canvas.pixels[i];
    image.pixels[i] = glm::vec4(linear[(p >> 16) & 0xFF], linear[(p >> 8) & 0xFF],
                                linear[p & 0xFF], 1.0f);
  }
  io::WritePng(path, image);
}

}  // namespace tessera::cli::view
