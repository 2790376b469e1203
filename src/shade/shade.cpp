// shade: every covered sample of a VisibilityBuffer gets a colour from its
// instance's material, the scene's lights and the chosen model
// (detail/lighting.h), once per sample (deferred), in parallel over tiles;
// the box-filter resolve averages a pixel's samples, uncovered ones as
// transparent black, into premultiplied linear RGBA.
#include "shade/shade.h"

#include <tbb/blocked_range2d.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <bit>
#include <functional>
#include <string>
#include <vector>

#include "shade/detail/shader.h"

namespace tessera::shade {
namespace {

constexpr std::string_view kWhere = "shade";
/// Tiles of the shading pass: 32×32 pixels keep a tile's triangles hot in
/// the per-thread triangle cache (detail/shader.h) and give ~2000 tasks at 1080p.
constexpr int kTilePx = 32;

/// Pixel (x, y) and pattern sample s of a VisibilityBuffer index.
struct SampleCoordinates {
  int x, y, s;
};
SampleCoordinates CoordinatesOf(const VisibilityBuffer& buffer, std::size_t index) {
  const std::size_t count = buffer.pattern.offsets.size();
  const std::size_t pixel = index / count;
  return {static_cast<int>(pixel % buffer.width), static_cast<int>(pixel / buffer.width),
          static_cast<int>(index % count)};
}

std::string SampleName(const VisibilityBuffer& buffer, std::size_t index) {
  const SampleCoordinates c = CoordinatesOf(buffer, index);
  return "sample " + std::to_string(c.s) + " of pixel (" + std::to_string(c.x) + ", " +
         std::to_string(c.y) + ")";
}

void ValidateBuffer(const VisibilityBuffer& buffer) {
  if (buffer.width < 0 || buffer.height < 0 || buffer.pattern.offsets.empty()) {
    Fail(kWhere, "visibility buffer of " + std::to_string(buffer.width) + "x" +
                     std::to_string(buffer.height) + " pixels with " +
                     std::to_string(buffer.pattern.count()) + " samples cannot be shaded");
  }
  const std::size_t n = static_cast<std::size_t>(buffer.width) * buffer.height *
                        buffer.pattern.offsets.size();
  if (buffer.has_barycentrics() && (buffer.b1.size() != n || buffer.b2.size() != n)) {
    Fail(kWhere, "visibility buffer holds " + std::to_string(buffer.b1.size()) + " b1 and " +
                     std::to_string(buffer.b2.size()) + " b2 barycentrics for " +
                     std::to_string(n) + " samples");
  }
  if (buffer.mesh_id.size() != n || buffer.prim_id.size() != n) {
    Fail(kWhere, "visibility buffer holds " + std::to_string(buffer.mesh_id.size()) +
                     " mesh ids and " + std::to_string(buffer.prim_id.size()) +
                     " primitive ids for " + std::to_string(n) + " samples");
  }
}

/// A sample of the buffer as SurfaceShader reads it.
class BufferSample {
 public:
  BufferSample(const VisibilityBuffer& buffer, std::size_t index)
      : buffer_(buffer), index_(index) {}
  std::uint32_t mesh_id() const { return buffer_.mesh_id[index_]; }
  std::uint32_t prim_id() const { return buffer_.prim_id[index_]; }
  bool stored() const { return buffer_.has_barycentrics(); }
  float b1() const { return buffer_.b1[index_]; }
  float b2() const { return buffer_.b2[index_]; }
  glm::dvec2 position() const {
    const SampleCoordinates c = CoordinatesOf(buffer_, index_);
    return buffer_.SamplePosition(c.x, c.y, c.s);
  }
  std::string Name() const { return SampleName(buffer_, index_); }

 private:
  const VisibilityBuffer& buffer_;
  std::size_t index_;
};

/// Shades and resolves the pixels of one tile. Where the colour follows
/// from the ids, a sample with the previous covered sample's ids takes its
/// colour (the same value Color would compute: a face's pixels mostly
/// repeat one triangle's).
void ShadeTile(const VisibilityBuffer& buffer, detail::SurfaceShader& shader, bool by_ids,
               const tbb::blocked_range2d<int>& tile, Image& image) {
  const std::size_t count = buffer.pattern.offsets.size();
  // For a power-of-two count the reciprocal is exact, and x · 2^-k rounds
  // to the same double as x / 2^k: a multiply instead of four divisions.
  const bool power_of_two = std::has_single_bit(count);
  const double inverse = 1.0 / static_cast<double>(count);
  std::uint32_t last_mesh = kNoHit, last_prim = kNoHit;
  glm::dvec3 last_colour(0.0);
  for (int y = tile.rows().begin(); y < tile.rows().end(); ++y) {
    for (int x = tile.cols().begin(); x < tile.cols().end(); ++x) {
      const std::size_t pixel = static_cast<std::size_t>(y) * buffer.width + x;
      // Box filter in double: n equal float colours sum exactly (n < 2^29)
      // and divide back to the same float, so a fully covered pixel keeps its
      // sample colour bit for bit and k of n covered samples give alpha k/n.
      glm::dvec4 sum(0.0);
      for (std::size_t s = 0; s < count; ++s) {
        const std::size_t index = pixel * count + s;
        const std::uint32_t mesh = buffer.mesh_id[index];
        if (mesh == kNoHit) continue;
        const std::uint32_t prim = buffer.prim_id[index];
        if (!by_ids || mesh != last_mesh || prim != last_prim) {
          last_colour = shader.Color(BufferSample(buffer, index));
          last_mesh = mesh;
          last_prim = prim;
        }
        sum += glm::dvec4(last_colour, 1.0);
      }
      image.pixels[pixel] =
          glm::vec4(power_of_two ? sum * inverse : sum / static_cast<double>(count));
    }
  }
}

void ShadeFrame(const VisibilityBuffer& buffer, const detail::ShadingFrame& frame, int threads,
                Image& image) {
  image.width = buffer.width;
  image.height = buffer.height;
  // Every pixel is written below: a reused image keeps its memory.
  image.pixels.resize(static_cast<std::size_t>(buffer.width) * buffer.height);
  if (image.pixels.empty()) return;
  // Without barycentrics a sample's colour follows from its ids alone.
  const bool by_ids = !detail::NeedsBarycentrics(frame.shading);
  const tbb::blocked_range2d<int> all(0, buffer.height, kTilePx, 0, buffer.width, kTilePx);
  if (threads == 1) {
    detail::SurfaceShader shader(frame);
    ShadeTile(buffer, shader, by_ids, all, image);
    return;
  }
  // By reference: enumerable_thread_specific keeps copies of its arguments
  // (the frame holds the computed vertex normals of every mesh).
  tbb::enumerable_thread_specific<detail::SurfaceShader> shaders(std::cref(frame));
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(
        all,
        [&](const tbb::blocked_range2d<int>& tile) {
          ShadeTile(buffer, shaders.local(), by_ids, tile, image);
        },
        tbb::simple_partitioner());
  });
}

}  // namespace

std::optional<Shading> ParseShading(std::string_view text) {
  for (Shading s : {Shading::kNone, Shading::kAmbient, Shading::kFlat, Shading::kGouraud,
                    Shading::kPhong}) {
    if (text == ToString(s)) return s;
  }
  return std::nullopt;
}

std::string_view ToString(Shading shading) {
  switch (shading) {
    case Shading::kNone: return "none";
    case Shading::kAmbient: return "ambient";
    case Shading::kFlat: return "flat";
    case Shading::kGouraud: return "gouraud";
    case Shading::kPhong: return "phong";
  }
  return "?";
}

void Shade(const VisibilityBuffer& buffer, const scene::Scene& scene, const ShadeOptions& options,
           Image& out) {
  if (options.threads < 0) Fail(kWhere, "threads must be 0 (all) or positive");
  ValidateBuffer(buffer);
  detail::ShadingFrame frame = detail::MakeShadingFrame(scene, options);
  frame.rays = scene::ViewRays(scene.camera, buffer.width, buffer.height);
  const int threads = ResolveThreads(options.threads);
  try {
    ShadeFrame(buffer, frame, threads, out);
  } catch (const Error&) {
    // Tiles fail in any order; shading again on one thread reports the
    // first bad sample in buffer order, so the message is deterministic.
    if (threads == 1) throw;
    ShadeFrame(buffer, frame, 1, out);
  }
}

Image Shade(const VisibilityBuffer& buffer, const scene::Scene& scene,
            const ShadeOptions& options) {
  Image image;
  Shade(buffer, scene, options, image);
  return image;
}

Image Shade(const VisibilityBuffer& buffer, const scene::Scene& scene, Shading shading) {
  ShadeOptions options;
  options.shading = shading;
  return Shade(buffer, scene, options);
}

}  // namespace tessera::shade
