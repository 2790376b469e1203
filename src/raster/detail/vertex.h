// Vertex stage: vertices of an instance to clip space (P·V·M composed and
// applied in double) and their outcodes against the frustum and the guard
// band, either for the whole mesh or for the slots of one batch's window
// (setup.h). The arithmetic per vertex is the same everywhere, so every
// engine and every window size sees the same clip positions bit for bit.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "geometry/geometry.h"
#include "scene/scene.h"

namespace tessera::raster::detail {

struct ScreenCorners;  // setup.h
struct ScreenRecord;   // setup.h

/// Outcode bits, one per plane of FramePlanes in the same order, plus a bit
/// for a vertex whose clip position is not finite.
enum Outcode : std::uint16_t {
  kOutLeft = 1u << 0,    ///< x < -w
  kOutRight = 1u << 1,   ///< x > w
  kOutBottom = 1u << 2,  ///< y < -w
  kOutTop = 1u << 3,     ///< y > w
  kOutNear = 1u << 4,    ///< w < near
  kOutFar = 1u << 5,     ///< w > far
  kOutGuardLeft = 1u << 6,
  kOutGuardRight = 1u << 7,
  kOutGuardTop = 1u << 8,
  kOutGuardBottom = 1u << 9,
  kOutNonFinite = 1u << 10,
  kOutFrustumMask = 0x3F,
  kOutNearFarMask = kOutNear | kOutFar,
  kOutGuardMask = 0x3C0,
};

/// Outcode bits that send a triangle through the clipper (or to an error).
inline constexpr std::uint32_t kOutNeedsClip = kOutNearFarMask | kOutGuardMask | kOutNonFinite;

/// Indices into FramePlanes::planes (plane i sets outcode bit 1 << i).
inline constexpr int kPlaneNear = 4;
inline constexpr int kPlaneFar = 5;
inline constexpr int kFirstGuardPlane = 6;
inline constexpr int kNumFramePlanes = 10;

/// The clip half-spaces of a frame, in outcode-bit order: the frustum
/// (-w <= x <= w, -w <= y <= w, near <= w <= far; near and far are tested on
/// w = -z_view, which the projection reproduces exactly, rather than on z)
/// and the guard band |x_s|, |y_s| <= GuardBandPx(bits) in screen pixels
/// measured from the screen origin, written homogeneously:
///   x_s = (x/w + 1)/2·W <= G   <=>  (2G/W - 1)·w - x >= 0   (w > 0)
///   x_s >= -G                  <=>  (2G/W + 1)·w + x >= 0
///   y_s = (1 - y/w)/2·H <= G   <=>  y - (1 - 2G/H)·w >= 0
///   y_s >= -G                  <=>  (1 + 2G/H)·w - y >= 0
struct FramePlanes {
  std::array<geometry::ClipPlane, kNumFramePlanes> planes;
};

FramePlanes MakeFramePlanes(double near, double far, int width, int height, int subpixel_bits);

/// The outcode of one clip-space position (kOutNonFinite if any coordinate
/// is NaN or infinite).
std::uint16_t ComputeOutcode(const FramePlanes& planes, const glm::dvec4& clip);

/// Clip-space positions of one instance's vertices, SoA so that a later
/// SIMD vertex stage can fill lanes of each axis.
struct ClipSpaceVertices {
  std::vector<double> x, y, z, w;
  /// 32-bit, so that setup's packet collection gathers them in vectors.
  std::vector<std::uint32_t> outcode;

  glm::dvec4 Position(std::size_t i) const { return glm::dvec4(x[i], y[i], z[i], w[i]); }
};

/// clip = mvp · (x, y, z, 1) for every vertex, each row as
/// ((m0·x + m1·y) + (m2·z + m3)) in double, then the outcode.
void TransformVertices(const scene::Mesh& mesh, const glm::dmat4& mvp,
                       const FramePlanes& planes, ClipSpaceVertices& out);

/// Sizes `out` for n vertices (contents unspecified until transformed).
void ResizeClipSpaceVertices(std::size_t n, ClipSpaceVertices& out);

/// TransformVertices for vertices [begin, end) only, into an `out` already
/// sized for the mesh: the same arithmetic, so ranges may run in parallel.
/// Target 0 runs the scalar code, any other target bit its SIMD kernel
/// (TransformVertexRangeSimd), the same bits.
void TransformVertexRange(std::int64_t target, const scene::Mesh& mesh, const glm::dmat4& mvp,
                          const FramePlanes& planes, std::size_t begin, std::size_t end,
                          ClipSpaceVertices& out);

/// Transforms vertex first + j of the mesh into slot j of `out` (already
/// sized for at least count slots) for each j < count with used[j] != 0.
/// With target 0 the scalar code runs and other slots are left as they are;
/// any other target is a Highway target bit (detail/simd.h) whose SIMD kernel
/// (TransformVertexWindowSimd) writes every slot j < count, so the unused
/// ones hold transforms that nobody may read. Used slots are the same bits
/// either way.
void TransformVertexWindow(std::int64_t target, const scene::Mesh& mesh, const glm::dmat4& mvp,
                           const FramePlanes& planes, std::size_t first, std::size_t count,
                           const std::uint8_t* used, ClipSpaceVertices& out);

/// Transforms vertex ids[j] into slot j for j < count, skipping ids that are
/// not below mesh.num_vertices() (setup reports those before reading them;
/// with a non-zero target their slots hold unspecified values).
void TransformVertexList(std::int64_t target, const scene::Mesh& mesh, const glm::dmat4& mvp,
                         const FramePlanes& planes, const std::uint32_t* ids, std::size_t count,
                         ClipSpaceVertices& out);

/// The SIMD kernels of a Highway target (vertex_simd.cpp): one vertex per
/// double lane in TransformVertexRange's operation order, so each slot equals
/// the scalar code's bit for bit. The window variant writes all count slots.
/// (Range: slot = vertex, as TransformVertexRange.)
/// Throws Error if the build has no code for the target.
void TransformVertexWindowSimd(std::int64_t target, const scene::Mesh& mesh, const glm::dmat4& mvp,
                               const FramePlanes& planes, std::size_t first, std::size_t count,
                               ClipSpaceVertices& out);
void TransformVertexRangeSimd(std::int64_t target, const scene::Mesh& mesh, const glm::dmat4& mvp,
                              const FramePlanes& planes, std::size_t begin, std::size_t end,
                              ClipSpaceVertices& out);
void TransformVertexListSimd(std::int64_t target, const scene::Mesh& mesh, const glm::dmat4& mvp,
                             const FramePlanes& planes, const std::uint32_t* ids, std::size_t count,
                             ClipSpaceVertices& out);

/// The frame constants of the screen projection.
struct ProjectionParams {
  int width = 0, height = 0;
  int subpixel_bits = 8;
};

/// screen[j] for every slot of `clip`: setup's divide, viewport
/// (scene::ClipToScreen), snap (SnapToFixed, llround bit for bit, halves away
/// from zero), z/w and 1/w, by the SIMD kernel of a Highway target; equal to
/// the scalar projection wherever the clip position needs no clipping
/// (finite, inside near/far and the guard band), unspecified elsewhere.
void ProjectVerticesSimd(std::int64_t target, const ProjectionParams& params,
                         const ClipSpaceVertices& clip, ScreenCorners& screen);

/// ProjectVerticesSimd's bits for slots [begin, end) of `clip` into
/// records[begin, end), each with its slot's outcode (the frame's vertex
/// pass, setup.h MeshVertices); disjoint ranges may run in parallel.
void ProjectVertexRecordsSimd(std::int64_t target, const ProjectionParams& params,
                              const ClipSpaceVertices& clip, std::size_t begin, std::size_t end,
                              ScreenRecord* records);

}  // namespace tessera::raster::detail
