// Vertex stage: object space to clip space in double, and outcodes against the
// frustum and guard-band planes. The row order of the transform is fixed so
// that every engine reproduces clip positions bit for bit.
#include <cmath>

#include "raster/detail/fixed.h"
#include "raster/detail/vertex.h"

namespace tessera::raster::detail {

FramePlanes MakeFramePlanes(double near, double far, int width, int height,
                            int subpixel_bits) {
  const double g = GuardBandPx(subpixel_bits);
  const double gx = 2.0 * g / width;
  const double gy = 2.0 * g / height;
  using geometry::ClipPlane;
  FramePlanes f;
  f.planes = {
      ClipPlane(glm::dvec4(1, 0, 0, 1)),              // left:   x + w >= 0
      ClipPlane(glm::dvec4(-1, 0, 0, 1)),             // right:  w - x >= 0
      ClipPlane(glm::dvec4(0, 1, 0, 1)),              // bottom: y + w >= 0
      ClipPlane(glm::dvec4(0, -1, 0, 1)),             // top:    w - y >= 0
      ClipPlane(glm::dvec4(0, 0, 0, 1), -near),       // near:   w - n >= 0
      ClipPlane(glm::dvec4(0, 0, 0, -1), far),        // far:    f - w >= 0
      ClipPlane(glm::dvec4(1, 0, 0, gx + 1.0)),       // guard: x_s >= -G
      ClipPlane(glm::dvec4(-1, 0, 0, gx - 1.0)),      // guard: x_s <= G
      ClipPlane(glm::dvec4(0, -1, 0, 1.0 + gy)),      // guard: y_s >= -G (top)
      ClipPlane(glm::dvec4(0, 1, 0, gy - 1.0)),       // guard: y_s <= G (bottom)
  };
  return f;
}

std::uint16_t ComputeOutcode(const FramePlanes& planes, const glm::dvec4& clip) {
  if (!std::isfinite(clip.x) || !std::isfinite(clip.y) || !std::isfinite(clip.z) ||
      !std::isfinite(clip.w)) {
    return kOutNonFinite;
  }
  std::uint16_t code = 0;
  for (int i = 0; i < kNumFramePlanes; ++i) {
    // geometry::ClipPlane::Distance, inlined with the same operation order.
    const glm::dvec4& n = planes.planes[i].normal;
    const double d = ((n.x * clip.x + n.y * clip.y) + (n.z * clip.z + n.w * clip.w)) +
                     planes.planes[i].offset;
    if (d < 0.0) code |= static_cast<std::uint16_t>(1u << i);
  }
  return code;
}

void TransformVertices(const scene::Mesh& mesh, const glm::dmat4& mvp,
                       const FramePlanes& planes, ClipSpaceVertices& out) {
  ResizeClipSpaceVertices(mesh.num_vertices(), out);
  TransformVertexRange(0, mesh, mvp, planes, 0, mesh.num_vertices(), out);
}

void ResizeClipSpaceVertices(std::size_t n, ClipSpaceVertices& out) {
  out.x.resize(n);
  out.y.resize(n);
  out.z.resize(n);
  out.w.resize(n);
  out.outcode.resize(n);
}

namespace {

// clip = mvp · (x, y, z, 1), each row as ((m0·x + m1·y) + (m2·z + m3)), and
// the outcode, written to `slot`. GLM is column-major: mvp[c][r] is row r
// of column c.
inline void TransformInto(const scene::Mesh& mesh, const glm::dmat4& mvp,
                          const FramePlanes& planes, std::size_t i, std::size_t slot,
                          ClipSpaceVertices& out) {
  const auto row = [&mvp](int r, double x, double y, double z) {
    return (mvp[0][r] * x + mvp[1][r] * y) + (mvp[2][r] * z + mvp[3][r]);
  };
  const double x = mesh.x[i];
  const double y = mesh.y[i];
  const double z = mesh.z[i];
  const glm::dvec4 clip(row(0, x, y, z), row(1, x, y, z), row(2, x, y, z), row(3, x, y, z));
  out.x[slot] = clip.x;
  out.y[slot] = clip.y;
  out.z[slot] = clip.z;
  out.w[slot] = clip.w;
  out.outcode[slot] = ComputeOutcode(planes, clip);
}

}  // namespace

void TransformVertexRange(std::int64_t target, const scene::Mesh& mesh, const glm::dmat4& mvp,
                          const FramePlanes& planes, std::size_t begin, std::size_t end,
                          ClipSpaceVertices& out) {
  if (target != 0) {
    TransformVertexRangeSimd(target, mesh, mvp, planes, begin, end, out);
    return;
  }
  for (std::size_t i = begin; i < end; ++i) TransformInto(mesh, mvp, planes, i, i, out);
}

void TransformVertexWindow(std::int64_t target, const scene::Mesh& mesh, const glm::dmat4& mvp,
                           const FramePlanes& planes, std::size_t first, std::size_t count,
                           const std::uint8_t* used, ClipSpaceVertices& out) {
  if (target != 0) {
    TransformVertexWindowSimd(target, mesh, mvp, planes, first, count, out);
    return;
  }
  for (std::size_t j = 0; j < count; ++j) {
    if (used[j]) TransformInto(mesh, mvp, planes, first + j, j, out);
  }
}

void TransformVertexList(std::int64_t target, const scene::Mesh& mesh, const glm::dmat4& mvp,
                         const FramePlanes& planes, const std::uint32_t* ids, std::size_t count,
                         ClipSpaceVertices& out) {
  if (target != 0) {
    TransformVertexListSimd(target, mesh, mvp, planes, ids, count, out);
    return;
  }
  const std::size_t n = mesh.num_vertices();
  for (std::size_t j = 0; j < count; ++j) {
    if (ids[j] < n) TransformInto(mesh, mvp, planes, ids[j], j, out);
  }
}

}  // namespace tessera::raster::detail
