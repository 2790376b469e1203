// Frame setup and the sample loop of the object-space methods. Setup follows
// the z-buffer's definitions step by step (raster.h, docs/verification.md):
// the same transform arithmetic, outcodes, clip planes, fan, snap, facing and
// depth plane, so a triangle painted here covers exactly the samples it covers
// there, with the same stored depth and barycentrics.
#include "visibility/detail/frame.h"

#include <algorithm>
#include <cmath>
#include <new>
#include <numbers>
#include <span>
#include <utility>

#include "geometry/geometry.h"

namespace tessera::visibility::detail {

namespace {

// Fixed-point range of the sub-pixel grid: |coordinate| < 2^30 units, so
// products of two coordinate differences stay below 2^62 and every edge
// function fits in int64 (the derivation is raster/'s, which this mirrors).
constexpr int kFixedRangeBits = 30;
// Clip planes in outcode order: left, right, bottom, top, near, far, then the
// four guard-band planes at |x_s|, |y_s| = 2^(30 - bits) - 1 pixels.
constexpr int kNumPlanes = 10;
constexpr int kNearPlane = 4;
constexpr int kFarPlane = 5;
constexpr int kFirstGuard = 6;
constexpr std::uint32_t kFrustumBits = 0x3F;
constexpr std::uint32_t kNearFarBits = 0x30;
constexpr std::uint32_t kGuardBits = 0x3C0;

double GuardBandPx(int bits) { return std::ldexp(1.0, kFixedRangeBits - bits) - 1.0; }

struct Planes {
  std::array<geometry::ClipPlane, kNumPlanes> p;
};

Planes MakePlanes(const scene::Camera& camera, int width, int height, int bits) {
  const double g = GuardBandPx(bits);
  const double gx = 2.0 * g / width;
  const double gy = 2.0 * g / height;
  using geometry::ClipPlane;
  return Planes{
      {ClipPlane(glm::dvec4(1, 0, 0, 1)), ClipPlane(glm::dvec4(-1, 0, 0, 1)),
       ClipPlane(glm::dvec4(0, 1, 0, 1)), ClipPlane(glm::dvec4(0, -1, 0, 1)),
       ClipPlane(glm::dvec4(0, 0, 0, 1), -camera.near),
       ClipPlane(glm::dvec4(0, 0, 0, -1), camera.far), ClipPlane(glm::dvec4(1, 0, 0, gx + 1.0)),
       ClipPlane(glm::dvec4(-1, 0, 0, gx - 1.0)), ClipPlane(glm::dvec4(0, -1, 0, 1.0 + gy)),
       ClipPlane(glm::dvec4(0, 1, 0, gy - 1.0))}};
}

std::uint32_t Outcode(const Planes& planes, const glm::dvec4& p) {
  std::uint32_t code = 0;
  for (int i = 0; i < kNumPlanes; ++i) {
    if (planes.p[i].Distance(p) < 0.0) code |= 1u << i;
  }
  return code;
}

// The row order of the z-buffer's vertex stage, so clip positions agree bit for bit.
glm::dvec4 Transform(const glm::dmat4& m, double x, double y, double z) {
  const auto row = [&](int r) { return (m[0][r] * x + m[1][r] * y) + (m[2][r] * z + m[3][r]); };
  return glm::dvec4(row(0), row(1), row(2), row(3));
}

struct ScreenVertex {
  std::int64_t fx = 0, fy = 0;
  glm::dvec3 unsnapped{0.0};  // (x_s, y_s, z/w)
  double inv_w = 0.0;
  glm::dvec3 bary{0.0};
  glm::dvec3 view{0.0};
};

Edge MakeEdge(const ScreenVertex& a, const ScreenVertex& b) {
  const std::int64_t dx = b.fx - a.fx, dy = b.fy - a.fy;
  const bool top_left = dy < 0 || (dy == 0 && dx > 0);
  return Edge{a.fx, a.fy, dx, dy, top_left ? 0 : -1};
}

// The depth plane through three (x, y, d) points; false when vertical.
bool DepthPlane(const std::array<glm::dvec3, 3>& p, ScreenTriangle& t) {
  const glm::dvec3 u = p[1] - p[0];
  const glm::dvec3 v = p[2] - p[0];
  const double nz = u.x * v.y - u.y * v.x;
  if (nz == 0.0) return false;
  const double ddx = -(u.y * v.z - u.z * v.y) / nz;
  const double ddy = -(u.z * v.x - u.x * v.z) / nz;
  if (!std::isfinite(ddx) || !std::isfinite(ddy)) return false;
  t.x0 = p[0].x, t.y0 = p[0].y, t.d0 = p[0].z, t.ddx = ddx, t.ddy = ddy;
  return true;
}

// The fast contract's per-triangle terms, in the z-buffer setup's
// operations (DESIGN's precision contracts): the plane in double at each
// snapped vertex, rounded to fp32, and e0 at v0, the doubled snapped area.
void SetFastTerms(int bits, ScreenTriangle& t) {
  double z[3];
  for (int k = 0; k < 3; ++k) {
    const double x = std::ldexp(static_cast<double>(t.vx[k]), -bits);
    const double y = std::ldexp(static_cast<double>(t.vy[k]), -bits);
    z[k] = t.d0 + ((x - t.x0) * t.ddx + (y - t.y0) * t.ddy);
  }
  t.z0 = static_cast<float>(z[0]);
  t.dz1 = static_cast<float>(z[1]) - t.z0;
  t.dz2 = static_cast<float>(z[2]) - t.z0;
  t.twice_area = static_cast<float>(static_cast<double>(t.edges[0].Evaluate(t.vx[0], t.vy[0])));
  // Terms below 2^100 keep every product and sum of a sample finite.
  constexpr float kLargest = 0x1p100f;
  t.fast = std::fabs(t.z0) < kLargest && std::fabs(t.dz1) < kLargest && std::fabs(t.dz2) < kLargest;
}

enum class Fate { kNone = -1, kZeroArea = 0, kBackface = 1, kDrawn = 2 };

Fate SetupPiece(const Frame& frame, const RenderOptions& options, std::array<ScreenVertex, 3> v,
                ScreenTriangle& t) {
  std::int64_t area2 =
      (v[1].fx - v[0].fx) * (v[2].fy - v[0].fy) - (v[1].fy - v[0].fy) * (v[2].fx - v[0].fx);
  if (area2 == 0) return Fate::kZeroArea;
  const bool front = (options.front_face == FrontFace::kCcw) == (area2 < 0);
  if ((options.cull & kCullBackface) && !front) return Fate::kBackface;
  if (area2 < 0) std::swap(v[1], v[2]);
  const int bits = frame.subpixel_bits;
  t.edges = {MakeEdge(v[1], v[2]), MakeEdge(v[2], v[0]), MakeEdge(v[0], v[1])};
  const auto [x_lo, x_hi] = std::minmax({v[0].fx, v[1].fx, v[2].fx});
  const auto [y_lo, y_hi] = std::minmax({v[0].fy, v[1].fy, v[2].fy});
  t.px_min = static_cast<int>(std::max<std::int64_t>(0, x_lo >> bits));
  t.px_max = static_cast<int>(std::min<std::int64_t>(frame.width - 1, x_hi >> bits));
  t.py_min = static_cast<int>(std::max<std::int64_t>(0, y_lo >> bits));
  t.py_max = static_cast<int>(std::min<std::int64_t>(frame.height - 1, y_hi >> bits));
  if (!DepthPlane({v[0].unsnapped, v[1].unsnapped, v[2].unsnapped}, t)) {
    std::array<glm::dvec3, 3> snapped;
    for (int k = 0; k < 3; ++k) {
      snapped[k] = glm::dvec3(std::ldexp(static_cast<double>(v[k].fx), -bits),
                              std::ldexp(static_cast<double>(v[k].fy), -bits), v[k].unsnapped.z);
    }
    if (!DepthPlane(snapped, t)) return Fate::kZeroArea;
  }
  for (int k = 0; k < 3; ++k) {
    t.vx[k] = v[k].fx, t.vy[k] = v[k].fy;
    t.inv_w[k] = v[k].inv_w;
    t.bary[k] = v[k].bary;
    t.view[k] = v[k].view;
  }
  if (frame.precision == Precision::kFast) SetFastTerms(bits, t);
  return Fate::kDrawn;
}

// Near/far planes the outcodes ask for, then the guard planes any remaining
// vertex is outside of (as the z-buffer clips). False when nothing remains.
bool Clip(const Planes& planes, std::uint32_t any_out, std::vector<geometry::ClipVertex>& poly,
          std::vector<geometry::ClipVertex>& scratch) {
  std::array<geometry::ClipPlane, kNumPlanes> use;
  std::size_t n = 0;
  if (any_out & (1u << kNearPlane)) use[n++] = planes.p[kNearPlane];
  if (any_out & (1u << kFarPlane)) use[n++] = planes.p[kFarPlane];
  if (!geometry::ClipPolygon(poly, std::span(use.data(), n), scratch)) return false;
  std::uint32_t guard = 0;
  for (const geometry::ClipVertex& v : poly) guard |= Outcode(planes, v.position) & kGuardBits;
  n = 0;
  for (int i = kFirstGuard; i < kNumPlanes; ++i) {
    if (guard & (1u << i)) use[n++] = planes.p[i];
  }
  return geometry::ClipPolygon(poly, std::span(use.data(), n), scratch);
}

void ValidateInput(const scene::Scene& scene, const RenderOptions& options,
                   const SamplePattern& pattern, const std::string& where) {
  const int bits = options.subpixel_bits;
  if (bits != 4 && bits != 8 && bits != 12 && bits != 16) {
    Fail(where, "subpixel_bits is " + std::to_string(bits) + "; use 4, 8, 12 or 16");
  }
  const double limit = GuardBandPx(bits);
  if (scene.width < 1 || scene.height < 1 || scene.width > limit || scene.height > limit) {
    Fail(where, "image size " + std::to_string(scene.width) + "x" + std::to_string(scene.height) +
                    " is outside the fixed-point range at " + std::to_string(bits) +
                    " sub-pixel bits");
  }
  if (pattern.offsets.empty()) Fail(where, "the sample pattern has no samples");
  for (const glm::dvec2& o : pattern.offsets) {
    for (double c : {o.x, o.y}) {
      if (!(c >= 0.0 && c < 1.0) || std::floor(c * 16.0) != c * 16.0) {
        Fail(where, "sample offsets must be multiples of 1/16 in [0, 1)");
      }
    }
  }
  scene::ValidateCamera(scene.camera, scene.width, scene.height, where);
}

struct InstanceContext {
  const Planes* planes;
  glm::dmat4 mvp, model_view;
  std::uint32_t mesh_id;
  std::string where;
};

// Sets up triangle `t` of one instance; returns its fate (the highest of its pieces).
Fate SetupTriangle(const InstanceContext& ic, const scene::Mesh& mesh, std::size_t t,
                   const RenderOptions& options, Frame& frame,
                   std::vector<geometry::ClipVertex> (&poly)[2]) {
  std::array<glm::dvec4, 3> clip;
  std::array<glm::dvec3, 3> view;
  std::uint32_t all_out = ~0u, any_out = 0;
  for (int k = 0; k < 3; ++k) {
    const std::uint32_t i = mesh.indices[3 * t + k];
    if (i >= mesh.num_vertices()) {
      Fail(ic.where, "triangle " + std::to_string(t) + " uses vertex " + std::to_string(i) +
                         " but the mesh has " + std::to_string(mesh.num_vertices()) + " vertices");
    }
    clip[k] = Transform(ic.mvp, mesh.x[i], mesh.y[i], mesh.z[i]);
    view[k] = glm::dvec3(Transform(ic.model_view, mesh.x[i], mesh.y[i], mesh.z[i]));
    if (!std::isfinite(clip[k].x) || !std::isfinite(clip[k].y) || !std::isfinite(clip[k].z) ||
        !std::isfinite(clip[k].w)) {
      Fail(ic.where, "triangle " + std::to_string(t) + " uses vertex " + std::to_string(i) +
                         " whose clip-space position is not finite");
    }
    const std::uint32_t code = Outcode(*ic.planes, clip[k]);
    all_out &= code;
    any_out |= code;
  }
  if (all_out & kFrustumBits) return Fate::kNone;  // same image as clipping it away
  poly[0].clear();
  for (int k = 0; k < 3; ++k) {
    glm::dvec3 bary(0.0);
    bary[k] = 1.0;
    poly[0].push_back({clip[k], bary});
  }
  if ((any_out & (kNearFarBits | kGuardBits)) && !Clip(*ic.planes, any_out, poly[0], poly[1])) {
    return Fate::kNone;
  }
  const auto to_screen = [&](const geometry::ClipVertex& cv) {
    const glm::dvec4& p = cv.position;
    const glm::dvec2 s = scene::ClipToScreen(p.x, p.y, p.w, frame.width, frame.height);
    ScreenVertex sv;
    sv.fx = std::llround(std::ldexp(s.x, frame.subpixel_bits));
    sv.fy = std::llround(std::ldexp(s.y, frame.subpixel_bits));
    sv.unsnapped = glm::dvec3(s.x, s.y, p.z / p.w);
    sv.inv_w = 1.0 / p.w;
    sv.bary = cv.bary;
    sv.view = cv.bary.x * view[0] + cv.bary.y * view[1] + cv.bary.z * view[2];
    return sv;
  };
  const auto source = static_cast<std::uint32_t>(frame.sources.size());
  const auto first = static_cast<std::uint32_t>(frame.screen.size());
  Fate fate = Fate::kNone;
  const ScreenVertex v0 = to_screen(poly[0][0]);
  ScreenVertex prev = to_screen(poly[0][1]);
  for (std::size_t k = 2; k < poly[0].size(); ++k) {
    const ScreenVertex cur = to_screen(poly[0][k]);
    ScreenTriangle st;
    const Fate piece = SetupPiece(frame, options, {v0, prev, cur}, st);
    if (piece == Fate::kDrawn) {
      st.source = source;
      frame.screen.push_back(st);
    }
    fate = std::max(fate, piece);
    prev = cur;
  }
  if (fate == Fate::kDrawn) {
    SourceTriangle s;
    s.mesh = ic.mesh_id;
    s.prim = static_cast<std::uint32_t>(t);
    s.view = view;
    s.plane.n = glm::cross(view[1] - view[0], view[2] - view[0]);
    s.plane.c = glm::dot(s.plane.n, view[0]);
    s.first_screen = first;
    s.num_screen = static_cast<std::uint32_t>(frame.screen.size()) - first;
    frame.sources.push_back(s);
  }
  return fate;
}

}  // namespace

Frame SetupFrame(const scene::Scene& scene, const RenderOptions& options,
                 const SamplePattern& pattern, Stats& stats) {
  const std::string where = scene.source.empty() ? std::string("scene") : scene.source.string();
  ValidateInput(scene, options, pattern, where);
  Frame frame;
  frame.width = scene.width;
  frame.height = scene.height;
  frame.subpixel_bits = options.subpixel_bits;
  frame.format = options.depth;
  frame.precision = ContractOf(options);
  stats.info["precision"] = std::string(ToString(frame.precision));
  frame.tan_y = std::tan(scene.camera.fov_y_deg * std::numbers::pi / 360.0);
  frame.tan_x = frame.tan_y * scene.width / scene.height;
  for (const glm::dvec2& o : pattern.offsets) {
    frame.sample_x.push_back(static_cast<std::int64_t>(std::ldexp(o.x, options.subpixel_bits)));
    frame.sample_y.push_back(static_cast<std::int64_t>(std::ldexp(o.y, options.subpixel_bits)));
  }
  frame.view = scene::ViewMatrix(scene.camera);
  const double aspect = static_cast<double>(scene.width) / scene.height;
  const glm::dmat4 view_projection =
      scene::ProjectionMatrix(scene.camera, aspect, options.depth) * frame.view;
  const Planes planes = MakePlanes(scene.camera, scene.width, scene.height, options.subpixel_bits);
  std::size_t total = 0;
  for (const scene::Instance& instance : scene.instances) {
    if (instance.mesh < scene.meshes.size()) total += scene.meshes[instance.mesh].num_triangles();
  }
  try {
    frame.sources.reserve(total);  // most triangles make one screen triangle
    frame.screen.reserve(total);
  } catch (const std::bad_alloc&) {
    Fail(where, "cannot allocate the object-space setup of " + std::to_string(total) +
                    " triangles");
  }
  std::vector<geometry::ClipVertex> poly[2];
  std::int64_t input = 0, counts[4] = {0, 0, 0, 0};
  ScopedTimer timer(stats, "visibility.setup");
  for (std::size_t i = 0; i < scene.instances.size(); ++i) {
    const scene::Instance& instance = scene.instances[i];
    InstanceContext ic{&planes, view_projection * instance.model, frame.view * instance.model,
                       static_cast<std::uint32_t>(i), where + ": instance " + std::to_string(i)};
    if (instance.mesh >= scene.meshes.size()) {
      Fail(ic.where, "uses mesh " + std::to_string(instance.mesh) + " but the scene has " +
                         std::to_string(scene.meshes.size()) + " meshes");
    }
    const scene::Mesh& mesh = scene.meshes[instance.mesh];
    if (mesh.indices.size() % 3 != 0) {
      Fail(ic.where, "the index buffer has " + std::to_string(mesh.indices.size()) +
                         " entries, not a multiple of 3");
    }
    input += static_cast<std::int64_t>(mesh.num_triangles());
    for (std::size_t t = 0; t < mesh.num_triangles(); ++t) {
      ++counts[static_cast<int>(SetupTriangle(ic, mesh, t, options, frame, poly)) + 1];
    }
  }
  stats.Add("triangles.input", input);
  stats.Add("triangles.culled.frustum", counts[0]);
  stats.Add("triangles.culled.zero_area", counts[1]);
  stats.Add("triangles.culled.backface", counts[2]);
  stats.Add("triangles.rasterized", counts[3]);
  return frame;
}

void ResetBuffer(const scene::Scene& scene, const Frame& frame, const SamplePattern& pattern,
                 VisibilityBuffer& out) {
  try {
    out.Reset(frame.width, frame.height, pattern, frame.format);
  } catch (const std::bad_alloc&) {
    Fail(scene.source.empty() ? std::string("scene") : scene.source.string(),
         "cannot allocate per-sample buffers for " + std::to_string(frame.width) + "x" +
             std::to_string(frame.height) + " pixels");
  }
}

glm::dvec3 PointOnPlane(const Frame& frame, const Plane& plane, double x, double y) {
  const glm::dvec3 ray((2.0 * x / frame.width - 1.0) * frame.tan_x,
                       (1.0 - 2.0 * y / frame.height) * frame.tan_y, -1.0);
  return ray * (plane.c / glm::dot(plane.n, ray));
}

namespace {

// Whether the sample at fixed-point (sx, sy) lies on the constraints' sides.
// The side is taken at the point where the sample's view ray meets the
// source triangle's plane; every piece of a triangle evaluates the same
// expression on the same inputs, so the pieces split its samples exactly
// (a NaN, for a ray parallel to the plane, goes to the negative side).
bool OnSides(const Frame& frame, const Plane& source, const std::vector<Constraint>& constraints,
             std::int32_t c, std::int64_t sx, std::int64_t sy) {
  const glm::dvec3 p =
      PointOnPlane(frame, source, std::ldexp(static_cast<double>(sx), -frame.subpixel_bits),
                   std::ldexp(static_cast<double>(sy), -frame.subpixel_bits));
  for (; c >= 0; c = constraints[c].parent) {
    const bool positive = constraints[c].plane.Side(p) >= 0.0;
    if (positive != constraints[c].positive) return false;
  }
  return true;
}

}  // namespace

bool CoversSample(const Frame& frame, const ScreenTriangle& t,
                  const std::vector<Constraint>& constraints, std::int32_t constraint,
                  std::int64_t sx, std::int64_t sy) {
  for (const Edge& e : t.edges) {
    if (e.Evaluate(sx, sy) + e.bias < 0) return false;
  }
  return constraint < 0 ||
         OnSides(frame, frame.sources[t.source].plane, constraints, constraint, sx, sy);
}

namespace {

// What one paint call may touch: the sides of a cut piece (constraint -1:
// the whole triangle), a pixel box within the triangle's, and whether the
// z-buffer's depth test (strictly closer wins, so ties keep the earlier
// triangle) applies.
struct PaintScope {
  const std::vector<Constraint>* constraints = nullptr;
  std::int32_t constraint = -1;
  int px_min = 0, px_max = -1, py_min = 0, py_max = -1;
  bool depth_test = false;
};

// The fast contract's stored depth at a sample whose unbiased edge values
// opposite v1 and v2 are e1, e2: w_k = f32(f64(e_k)) / f32(2A), z = z0 +
// (w1·(z1 - z0) + w2·(z2 - z0)) in fp32, clamped, stored as StoreDepth
// stores double(z); the z-buffer's operations one for one.
float FastDepth(const ScreenTriangle& t, std::int64_t e1, std::int64_t e2, DepthFormat format) {
  const float w1 = static_cast<float>(static_cast<double>(e1)) / t.twice_area;
  const float w2 = static_cast<float>(static_cast<double>(e2)) / t.twice_area;
  const float z = std::clamp(t.z0 + (w1 * t.dz1 + w2 * t.dz2), 0.0f, 1.0f);
  return StoreDepth(format, static_cast<double>(z));
}

std::int64_t Paint(const Frame& frame, const ScreenTriangle& t, const PaintScope& scope,
                   VisibilityBuffer& out) {
  const int bits = frame.subpixel_bits;
  const int num_samples = static_cast<int>(frame.sample_x.size());
  const SourceTriangle& source = frame.sources[t.source];
  std::int64_t written = 0;
  for (int py = scope.py_min; py <= scope.py_max; ++py) {
    for (int px = scope.px_min; px <= scope.px_max; ++px) {
      for (int s = 0; s < num_samples; ++s) {
        const std::int64_t sx = (static_cast<std::int64_t>(px) << bits) + frame.sample_x[s];
        const std::int64_t sy = (static_cast<std::int64_t>(py) << bits) + frame.sample_y[s];
        const std::int64_t e0 = t.edges[0].Evaluate(sx, sy);
        if (e0 + t.edges[0].bias < 0) continue;
        const std::int64_t e1 = t.edges[1].Evaluate(sx, sy);
        if (e1 + t.edges[1].bias < 0) continue;
        const std::int64_t e2 = t.edges[2].Evaluate(sx, sy);
        if (e2 + t.edges[2].bias < 0) continue;
        if (scope.constraint >= 0 &&
            !OnSides(frame, source.plane, *scope.constraints, scope.constraint, sx, sy)) {
          continue;
        }
        // Depth and perspective-correct barycentrics as the z-buffer computes them.
        const double x = std::ldexp(static_cast<double>(sx), -bits);
        const double y = std::ldexp(static_cast<double>(sy), -bits);
        const std::size_t index = (static_cast<std::size_t>(py) * frame.width + px) *
                                      static_cast<std::size_t>(num_samples) +
                                  s;
        const float stored =
            t.fast ? FastDepth(t, e1, e2, frame.format)
                   : StoreDepth(
                         frame.format,
                         std::clamp(t.d0 + ((x - t.x0) * t.ddx + (y - t.y0) * t.ddy), 0.0, 1.0));
        if (scope.depth_test && !DepthCloser(frame.format, stored, out.depth[index])) continue;
        const double q0 = static_cast<double>(e0) * t.inv_w[0];
        const double q1 = static_cast<double>(e1) * t.inv_w[1];
        const double q2 = static_cast<double>(e2) * t.inv_w[2];
        const glm::dvec3 beta =
            ((q0 * t.bary[0] + q1 * t.bary[1]) + q2 * t.bary[2]) / ((q0 + q1) + q2);
        out.depth[index] = stored;
        out.mesh_id[index] = source.mesh;
        out.prim_id[index] = source.prim;
        out.b1[index] = static_cast<float>(beta.y);
        out.b2[index] = static_cast<float>(beta.z);
        ++written;
      }
    }
  }
  return written;
}

}  // namespace

std::int64_t PaintPiece(const Frame& frame, const ScreenTriangle& t,
                        const std::vector<Constraint>& constraints, std::int32_t constraint,
                        VisibilityBuffer& out) {
  const PaintScope scope{&constraints, constraint, t.px_min, t.px_max, t.py_min, t.py_max, false};
  return Paint(frame, t, scope, out);
}

std::int64_t PaintDepthTested(const Frame& frame, const ScreenTriangle& t, const PixelBox& box,
                              VisibilityBuffer& out) {
  const PaintScope scope{nullptr,
                         -1,
                         std::max(box.x0, t.px_min),
                         std::min(box.x1, t.px_max),
                         std::max(box.y0, t.py_min),
                         std::min(box.y1, t.py_max),
                         true};
  return Paint(frame, t, scope, out);
}

}  // namespace tessera::visibility::detail
