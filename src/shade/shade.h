// shade: colour from visibility. Reads a VisibilityBuffer and the scene's
// materials and lights; knows nothing of how visibility was computed. Every
// covered sample is shaded once (deferred), in parallel over tiles.
#pragma once

#include <optional>
#include <string_view>
#include <vector>

#include "core/core.h"
#include "scene/scene.h"

namespace tessera::shade {

enum class Shading { kNone, kAmbient, kFlat, kGouraud, kPhong };
/// Parses "none", "ambient", "flat", "gouraud", "phong"; nullopt otherwise.
std::optional<Shading> ParseShading(std::string_view text);
std::string_view ToString(Shading shading);

/// How missing vertex normals are computed from the adjacent faces.
///   kAverage: the lecture's Res = (1/n)·Σ Ni over unit face normals (the
///             default: it follows the lecture and does not let one large
///             face dominate a vertex shared with many small ones);
///   kArea:    Σ of unnormalised cross products, i.e. weighted by area.
enum class NormalWeighting { kAverage, kArea };

struct ShadeOptions {
  Shading shading = Shading::kFlat;
  NormalWeighting normals = NormalWeighting::kAverage;
  int threads = 0;  ///< 0: all hardware threads; the image is the same for any count
};

/// Unit vertex normals (SoA, object space) of a mesh from its faces.
/// Degenerate faces contribute nothing; a vertex they alone use gets (0,0,0).
/// Throws Error when an index is out of range.
struct VertexNormals {
  std::vector<float> x, y, z;
};
VertexNormals ComputeVertexNormals(const scene::Mesh& mesh, NormalWeighting weighting);

/// Shades every covered sample and resolves each pixel with a box filter
/// (the mean over all its samples, uncovered ones counting as transparent
/// black) into a buffer.width × buffer.height linear RGBA image with
/// premultiplied alpha: k of n samples covered give alpha k/n. A covered
/// sample has alpha 1 (material opacity belongs to the A-buffer's resolve).
///   none:    a false colour per mesh id (Fibonacci hash of the id → hue).
///   ambient: I = ka·Ia·C with Ia = 1: the light is only ambient (the
///            lecture's primitive model), so ka = 1 shows the colour C.
///   flat:    Bouknight's constant shading: the local model (scene.h,
///            Material) once per face, with the world-space face normal
///            (model matrix applied, in double) at the face's centroid.
///   gouraud: the local model at the three vertices with vertex normals
///            (the mesh's, else ComputeVertexNormals), colours interpolated.
///   phong:   normals (and positions) interpolated, renormalised, the model
///            evaluated per sample.
/// Lighting is two-sided: normals are turned to the side of the face the eye
/// sees. The barycentrics of the buffer are perspective-correct, so every
/// interpolation is too. Deterministic for any thread count. Throws Error
/// when the buffer's arrays do not match its size, a sample names a mesh,
/// triangle or vertex the scene does not have, or mesh normals are malformed.
Image Shade(const VisibilityBuffer& buffer, const scene::Scene& scene,
            const ShadeOptions& options);
Image Shade(const VisibilityBuffer& buffer, const scene::Scene& scene, Shading shading);
/// The same into `out`, whose memory is reused (a viewer's frame after
/// frame).
void Shade(const VisibilityBuffer& buffer, const scene::Scene& scene, const ShadeOptions& options,
           Image& out);

/// The A-buffer resolve (Carpenter 1984): every fragment shaded once with
/// the model of `options` at its barycentrics (exactly as Shade shades a
/// sample), then per sample the fragments covering it composited front to
/// back, C += T·α·c, T *= 1 − α (stopping at an opaque one), and the
/// pixel's samples averaged (box filter) into premultiplied RGBA: alpha is
/// the mean of 1 − T. An opaque, 1-sample buffer resolves to exactly the
/// image Shade makes of the equivalent z-buffer. Throws Error for a malformed
/// buffer (sizes, unsorted offsets, ids the scene does not have).
Image ResolveFragments(const FragmentBuffer& buffer, const scene::Scene& scene,
                       const ShadeOptions& options);

}  // namespace tessera::shade
