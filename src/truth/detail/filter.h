// The intersection filter of the trace (an Embree context filter): it drops
// hits on triangles that precision splitting replaced, applies the backface
// rule when asked, and re-checks hits on ill-conditioned triangles in double
// precision, so that a float edge test that accepted a ray passing pixels
// away from a needle-like triangle cannot stand.
#pragma once

#include <embree3/rtcore.h>

#include <cstdint>
#include <glm/glm.hpp>
#include <type_traits>
#include <vector>

namespace tessera::truth::detail {

/// What the filter reads about one Embree geometry (indexed by geomID).
struct GeometryView {
  const float* vertices = nullptr;          ///< camera-relative xyz
  const std::uint32_t* indices = nullptr;   ///< 3 per triangle
  const std::uint64_t* replaced = nullptr;  ///< bit per triangle; null: none replaced
  const std::uint64_t* recheck = nullptr;   ///< bit per triangle: ill-conditioned
  bool any_flags() const { return replaced != nullptr || recheck != nullptr; }
};

inline bool TestBit(const std::uint64_t* bits, std::uint32_t i) {
  return bits != nullptr && ((bits[i >> 6] >> (i & 63)) & 1u) != 0;
}
inline void SetBit(std::vector<std::uint64_t>& bits, std::size_t count, std::size_t i) {
  if (bits.empty()) bits.assign((count + 63) / 64, 0);
  bits[i >> 6] |= std::uint64_t{1} << (i & 63);
}

enum class Cull : int { kNone, kKeepCcw, kKeepCw };

/// The intersect context of a trace: Embree hands &base back to the filter,
/// which recovers the whole struct (base is the first member of a
/// standard-layout struct, so the two addresses are the same).
struct FilterContext {
  RTCIntersectContext base;
  const GeometryView* geometries = nullptr;
  Cull cull = Cull::kNone;
};
static_assert(std::is_standard_layout_v<FilterContext>);

void HitFilter(const RTCFilterFunctionNArguments* args);

/// Whether triangle (a, b, c) (camera-relative) is ill-conditioned as seen
/// from the eye: a corner of its projection onto the unit sphere is sharper
/// than asin(1/8). Near a corner of angle α the two float edge tests are
/// ambiguous up to ~2·noise/α beyond it (noise: a few 2^-24 of the vertex
/// distance), so for α above the bound that stays within the 16·2^-24
/// tolerance of RayMeetsTriangle; below it every hit is re-checked.
bool IllConditioned(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c);

/// True when the ray from the origin along `dir` passes through triangle
/// (a, b, c), or within the float truth's error of it: 16·2^-24 of the
/// farthest vertex's distance (each coordinate is rounded by 2^-24 of itself
/// and Embree's edge test adds a few such roundings).
bool RayMeetsTriangle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c,
                      const glm::dvec3& dir);

}  // namespace tessera::truth::detail
