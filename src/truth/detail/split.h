// Precision splitting. A float vertex is off by up to 2^-24 of its distance
// from the eye, so a triangle much larger than its distance from the eye
// (guard_band: 1e5 units seen from 3) has edges misplaced by pixels. Such
// triangles are clipped to the view volume and cut into depth slabs
// [n·2^k, n·2^(k+1)), so that every piece's vertices lie within ~2.6 times the
// depth of any ray that hits it (derivation in docs/verification.md).
#pragma once

#include <array>
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "geometry/geometry.h"
#include "scene/scene.h"
#include "truth/detail/camera_rays.h"

namespace tessera::truth::detail {

/// The camera's view volume in camera-relative world space, widened so that
/// its clip edges stay away from every ray: 2 px beyond the image sides, and
/// near/2 .. 2·far in depth (the rays' tnear/tfar decide there).
struct ViewVolume {
  glm::dvec3 forward{0.0};
  double near = 0.0;
  std::array<geometry::ClipPlane, 6> planes;
};
ViewVolume MakeViewVolume(const RayFrame& frame, const scene::Camera& camera);

/// Per-vertex code: bit i set when the vertex is outside plane i, bits 8+
/// the depth slab floor(log2(w / near)) (clamped), so that a triangle can be
/// kept as is when its three codes are equal and zero in the low bits.
std::uint16_t VertexCode(const ViewVolume& volume, const glm::dvec3& p);

/// The pieces that replace an instance's split triangles, as an Embree
/// triangle mesh of their own, and what each piece was cut from.
struct Pieces {
  std::vector<std::uint64_t> replaced;  ///< bit per mesh triangle; empty when none is
  std::size_t num_replaced = 0;
  std::vector<std::uint64_t> recheck;        ///< bit per mesh triangle: IllConditioned
  std::vector<std::uint64_t> piece_recheck;  ///< bit per piece: IllConditioned
  std::vector<float> vertices;               ///< camera-relative xyz, 3 per piece corner
  std::vector<std::uint32_t> indices;        ///< 3 per piece
  std::vector<std::uint32_t> prim;           ///< the mesh triangle of each piece
  std::vector<glm::dvec2> bary;              ///< (b1, b2) in that triangle, per corner
  std::vector<std::uint8_t> piece_ill;       ///< while splitting: IllConditioned per piece
  std::size_t num_pieces() const { return prim.size(); }
};

/// Triangle `prim`, with camera-relative vertices `p`, cut into slab pieces
/// inside the view volume and appended to `out` (replaced is not touched).
void SplitTriangle(const ViewVolume& volume, const std::array<glm::dvec3, 3>& p, std::uint32_t prim,
                   Pieces& out);

/// Whether a triangle with these vertex codes must be split: it crosses a
/// slab boundary or a side of the view volume without lying wholly outside
/// one plane (then no ray can hit it and it is left alone).
bool NeedsSplit(std::uint16_t c0, std::uint16_t c1, std::uint16_t c2);

}  // namespace tessera::truth::detail
