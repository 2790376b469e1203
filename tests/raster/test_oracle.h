// Test-side oracle for the rasterizer: scenes built in code, the tiled engine
// held against the reference engine, camera rays from the camera's own basis
// (independent of scene's matrices), ray-triangle hits in double, and the
// edge band (how far snapping may move a projected edge).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "core/core.h"
#include "raster/raster.h"
#include "scene/scene.h"

namespace tessera::raster::testing {

/// The message of the Error `fn` throws, or "no error".
inline std::string ErrorOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

/// Asserts that two visibility buffers hold the same samples bit for bit
/// (bit patterns, so that -0 against +0 or NaN payloads would show), and the
/// same stored barycentrics, if any.
inline void ExpectSameVisibility(const VisibilityBuffer& a, const VisibilityBuffer& b) {
  ASSERT_EQ(a.num_samples(), b.num_samples());
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.has_barycentrics(), b.has_barycentrics());
  for (std::size_t i = 0; i < a.num_samples(); ++i) {
    ASSERT_EQ(a.mesh_id[i], b.mesh_id[i]) << "sample " << i;
    ASSERT_EQ(a.prim_id[i], b.prim_id[i]) << "sample " << i;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(a.depth[i]), std::bit_cast<std::uint32_t>(b.depth[i]))
        << "sample " << i;
    if (!a.has_barycentrics()) continue;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(a.b1[i]), std::bit_cast<std::uint32_t>(b.b1[i]))
        << "sample " << i;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(a.b2[i]), std::bit_cast<std::uint32_t>(b.b2[i]))
        << "sample " << i;
  }
}

/// The reference engine's frame: the oracle of the tiled engine, rendered
/// once where many tiled frames are held against it (it does not depend on
/// threads, tile_px or isa). Its visibility carries the sample pattern.
struct ReferenceFrame {
  VisibilityBuffer visibility;
  Stats stats;
};

inline ReferenceFrame RenderReference(const scene::Scene& s, const RenderOptions& options,
                                      const SamplePattern& pattern) {
  ReferenceFrame r;
  RasterizeReference(s, options, pattern, r.visibility, r.stats);
  return r;
}

/// Renders `s` with the tiled engine on the reference's pattern and expects
/// the reference's frame: the same samples bit for bit and every counter of
/// the reference's contract equal (the tiled engine adds blocks.*, bins.*
/// and threads). Returns the tiled stats.
inline Stats ExpectTiledMatches(const scene::Scene& s, const RenderOptions& options,
                                const ReferenceFrame& reference) {
  VisibilityBuffer tiled;
  Stats stats;
  RasterizeTiled(s, options, reference.visibility.pattern, tiled, stats);
  ExpectSameVisibility(reference.visibility, tiled);
  for (const auto& [key, value] : reference.stats.counts) {
    const auto it = stats.counts.find(key);
    if (it == stats.counts.end()) {
      ADD_FAILURE() << "the tiled engine does not count " << key;
    } else {
      EXPECT_EQ(it->second, value) << key;
    }
  }
  EXPECT_EQ(stats.info["engine"], "tiled");
  return stats;
}

/// The same against a reference frame rendered for this call.
inline Stats ExpectTiledMatches(const scene::Scene& s, const RenderOptions& options,
                                const SamplePattern& pattern) {
  return ExpectTiledMatches(s, options, RenderReference(s, options, pattern));
}

/// The same triangles with their vertices stored in a random order (the
/// indices remapped), so that no batch's index window is local.
inline scene::Mesh ShuffleVertices(const scene::Mesh& m, std::mt19937_64& rng) {
  std::vector<std::uint32_t> order(m.x.size());
  for (std::uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);
  scene::Mesh out = m;
  for (std::size_t i = 0; i < order.size(); ++i) {
    out.x[order[i]] = m.x[i];
    out.y[order[i]] = m.y[i];
    out.z[order[i]] = m.z[i];
  }
  for (std::uint32_t& id : out.indices) id = order[id];
  return out;
}

/// The raster tests' camera: at the origin looking down -z, 90° vertical
/// field of view (so NDC x, y = view x, y / w), near 0.5, far `far`.
inline scene::Camera Camera90(double far = 9.0) {
  scene::Camera c;
  c.eye = glm::dvec3(0.0);
  c.target = glm::dvec3(0, 0, -1);
  c.fov_y_deg = 90.0;
  c.near = 0.5;
  c.far = far;
  return c;
}

/// A scene with one camera and no meshes.
inline scene::Scene MakeScene(int width, int height, const scene::Camera& camera) {
  scene::Scene s;
  s.width = width;
  s.height = height;
  s.camera = camera;
  return s;
}

/// The RenderOptions::isa names this build and CPU run, portable first: each
/// is probed with an empty 8x8 frame of the tiled engine, which refuses a
/// target the CPU lacks (the A-buffer picks its target the same way).
inline std::vector<std::string> RunnableIsas() {
  std::vector<std::string> out;
  for (const char* isa : {"scalar", "sse4", "avx2", "avx512"}) {
    RenderOptions options;
    options.isa = *ParseIsa(isa);
    VisibilityBuffer probe;
    Stats stats;
    try {
      RasterizeTiled(MakeScene(8, 8, Camera90()), options, SamplePattern::Center(), probe, stats);
    } catch (const Error&) {
      continue;
    }
    out.push_back(isa);
  }
  return out;
}

/// Adds `mesh` as a new mesh with one instance placed by `model`.
inline void AddInstance(scene::Scene& s, const scene::Mesh& mesh, const glm::dmat4& model) {
  s.meshes.push_back(mesh);
  scene::Instance instance;
  instance.mesh = static_cast<std::uint32_t>(s.meshes.size() - 1);
  instance.model = model;
  s.instances.push_back(instance);
}

inline void AddTriangle(scene::Mesh& m, glm::dvec3 a, glm::dvec3 b, glm::dvec3 c) {
  for (const glm::dvec3& p : {a, b, c}) {
    m.indices.push_back(static_cast<std::uint32_t>(m.x.size()));
    m.x.push_back(static_cast<float>(p.x));
    m.y.push_back(static_cast<float>(p.y));
    m.z.push_back(static_cast<float>(p.z));
  }
}

/// The camera's orthonormal basis and image-plane scales, from its
/// definition: view looks along `forward`; a sample (sx, sy) in pixels has
/// the ray direction forward + right·a·ndc_x + up·b·ndc_y with
/// ndc = (2 sx / W - 1, 1 - 2 sy / H), a = tan(fov/2)·W/H, b = tan(fov/2).
/// Since dot(dir, forward) = 1, the ray parameter t is the view depth w.
struct CameraRays {
  glm::dvec3 eye, forward, right, up;
  double a = 1.0, b = 1.0;
  int width = 1, height = 1;
  double near = 0.1, far = 100.0;

  explicit CameraRays(const scene::Scene& s) {
    const scene::Camera& c = s.camera;
    eye = c.eye;
    forward = glm::normalize(c.target - c.eye);
    right = glm::normalize(glm::cross(forward, c.up));
    up = glm::cross(right, forward);
    b = std::tan(c.fov_y_deg * M_PI / 360.0);
    a = b * s.width / s.height;
    width = s.width;
    height = s.height;
    near = c.near;
    far = c.far;
  }
  /// Ray direction in view components (right, up, forward).
  glm::dvec3 ViewDir(glm::dvec2 sample) const {
    return glm::dvec3(a * (2.0 * sample.x / width - 1.0), b * (1.0 - 2.0 * sample.y / height),
                      1.0);
  }
  glm::dvec3 ToView(const glm::dvec3& p) const {
    const glm::dvec3 d = p - eye;
    return glm::dvec3(glm::dot(d, right), glm::dot(d, up), glm::dot(d, forward));
  }
  glm::dvec3 FromView(const glm::dvec3& v) const {
    return eye + right * v.x + up * v.y + forward * v.z;
  }
  /// The world point at view depth w seen at screen position (sx, sy).
  glm::dvec3 ScreenToWorld(glm::dvec2 s, double w) const { return FromView(ViewDir(s) * w); }
};

/// A triangle in view coordinates (right, up, forward = view depth).
using ViewTriangle = std::array<glm::dvec3, 3>;

/// Every triangle of the scene in view space, in submission order, with its
/// mesh id and prim id.
struct OracleTriangle {
  ViewTriangle v;
  std::uint32_t mesh_id = 0;
  std::uint32_t prim_id = 0;
};

inline std::vector<OracleTriangle> ViewTriangles(const scene::Scene& s, const CameraRays& cam) {
  std::vector<OracleTriangle> out;
  for (std::size_t i = 0; i < s.instances.size(); ++i) {
    const scene::Mesh& m = s.meshes[s.instances[i].mesh];
    const glm::dmat4& model = s.instances[i].model;
    for (std::size_t t = 0; t < m.num_triangles(); ++t) {
      OracleTriangle o;
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t j = m.indices[3 * t + k];
        const glm::dvec4 p = model * glm::dvec4(m.x[j], m.y[j], m.z[j], 1.0);
        o.v[k] = cam.ToView(glm::dvec3(p));
      }
      o.mesh_id = static_cast<std::uint32_t>(i);
      o.prim_id = static_cast<std::uint32_t>(t);
      out.push_back(o);
    }
  }
  return out;
}

/// A ray hit: view depth w and barycentrics of vertices 1 and 2.
struct Hit {
  double w = 0.0, b1 = 0.0, b2 = 0.0;
};

/// The ray from the eye along `dir` (view space) against the triangle, in
/// double (Cramer's rule on t·dir = v0 + b1 (v1 - v0) + b2 (v2 - v0)); the
/// hit must lie between the near and far planes.
inline std::optional<Hit> Intersect(const ViewTriangle& v, const glm::dvec3& dir, double near,
                                    double far) {
  const glm::dvec3 e1 = v[1] - v[0], e2 = v[2] - v[0];
  const glm::dvec3 p = glm::cross(dir, e2);
  const double det = glm::dot(e1, p);
  if (det == 0.0) return std::nullopt;
  const glm::dvec3 s = -v[0];
  const double b1 = glm::dot(s, p) / det;
  const glm::dvec3 q = glm::cross(s, e1);
  const double b2 = glm::dot(dir, q) / det;
  const double t = glm::dot(e2, q) / det;
  if (b1 < 0.0 || b2 < 0.0 || b1 + b2 > 1.0 || t < near || t > far) return std::nullopt;
  return Hit{t, b1, b2};
}

/// Distance in pixels from `sample` to the screen line g(s) = 0 of an affine
/// function g(s) = dot(n, ViewDir(s)) - c.
inline double AffineLineDistance(const CameraRays& cam, const glm::dvec3& n, double c,
                                 glm::dvec2 sample) {
  const double gx = n.x * cam.a * 2.0 / cam.width;
  const double gy = -n.y * cam.b * 2.0 / cam.height;
  const double g = glm::dot(n, cam.ViewDir(sample)) - c;
  const double grad = std::sqrt(gx * gx + gy * gy);
  return grad == 0.0 ? std::numeric_limits<double>::infinity() : std::abs(g) / grad;
}

/// Distance in pixels from `sample` to the nearest screen line that bounds the
/// triangle's visible region: the projected lines of its three edges (the
/// plane through the eye and the edge) and the lines where its plane meets
/// the near and far planes. Lines, not segments: conservative.
inline double BoundaryDistance(const CameraRays& cam, const ViewTriangle& v, glm::dvec2 sample) {
  double d = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    d = std::min(d, AffineLineDistance(cam, glm::cross(v[k], v[(k + 1) % 3]), 0.0, sample));
  }
  const glm::dvec3 normal = glm::cross(v[1] - v[0], v[2] - v[0]);
  // A point at depth w on the ray is w·dir: on the plane when w·n·dir = n·v0.
  for (double w : {cam.near, cam.far}) {
    d = std::min(d, AffineLineDistance(cam, normal * w, glm::dot(normal, v[0]), sample));
  }
  return d;
}

/// The edge band of the glossary, 2^-(bits+1)·√2 px, plus slack for the
/// double rounding of projection and clipping.
inline double EdgeBand(int bits) { return std::ldexp(1.0, -(bits + 1)) * std::sqrt(2.0) + 1e-7; }

/// A pattern of four samples on the 1/16 grid, one of them on the pixel corner.
inline SamplePattern FourSamples() {
  return SamplePattern{{glm::dvec2(0.0, 0.0), glm::dvec2(0.375, 0.125), glm::dvec2(0.625, 0.5),
                        glm::dvec2(0.1875, 0.8125)}};
}

}  // namespace tessera::raster::testing
