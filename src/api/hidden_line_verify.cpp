// Verification of hidden-line removal. Every sample a piece covers (the edge
// image's rule, visibility::ForEachPieceSample) is checked against Embree's
// hit at that sample: a visible piece must not have anything nearer than
// its own surface there, a hidden piece must. The reference depth at sample
// s is the nearest of the edge point's depth and the planes of the edge's
// front faces at s, so the faces beside the edge, tilted towards the eye,
// do not count as occluders. Disagreements are classified (docs/visibility.md).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "api/detail/hidden_line.h"
#include "truth/truth.h"
#include "visibility/visibility.h"

namespace tessera::api::detail {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Exact (double) view-space geometry of scene triangles: depth planes and
// screen polygons, independent of the rasterizer's snapped setup.
class Geometry {
 public:
  Geometry(const scene::Scene& scene, DepthFormat format)
      : scene_(scene), format_(format), view_(scene::ViewMatrix(scene.camera)) {
    tan_y_ = std::tan(scene.camera.fov_y_deg * std::numbers::pi / 360.0);
    tan_x_ = tan_y_ * scene.width / scene.height;
  }

  std::array<glm::dvec3, 3> Vertices(std::uint32_t mesh, std::uint32_t prim) const {
    const scene::Instance& inst = scene_.instances[mesh];
    const scene::Mesh& m = scene_.meshes[inst.mesh];
    const glm::dmat4 mv = view_ * inst.model;
    std::array<glm::dvec3, 3> v;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t i = m.indices[3 * static_cast<std::size_t>(prim) + k];
      v[k] = glm::dvec3(mv * glm::dvec4(m.x[i], m.y[i], m.z[i], 1.0));
    }
    return v;
  }

  bool Front(std::uint32_t mesh, std::uint32_t prim, FrontFace front_face) const {
    const auto v = Vertices(mesh, prim);
    const double s = glm::dot(glm::cross(v[1] - v[0], v[2] - v[0]), v[0]);
    return front_face == FrontFace::kCcw ? s < 0.0 : s > 0.0;
  }

  // Window depth where the view ray through screen point s meets the plane
  // of the triangle; NaN when parallel or behind the eye.
  double DepthAt(std::uint32_t mesh, std::uint32_t prim, glm::dvec2 s) const {
    const auto v = Vertices(mesh, prim);
    const glm::dvec3 n = glm::cross(v[1] - v[0], v[2] - v[0]);
    const glm::dvec3 ray((2.0 * s.x / scene_.width - 1.0) * tan_x_,
                         (1.0 - 2.0 * s.y / scene_.height) * tan_y_, -1.0);
    const double w = glm::dot(n, v[0]) / glm::dot(n, ray);
    if (!(w > 0.0) || !std::isfinite(w)) return kNaN;
    return WindowDepth(format_, scene_.camera.near, scene_.camera.far, w);
  }

  // |∇d| of the plane at s (d is affine in screen position); infinite when undefined.
  double Gradient(std::uint32_t mesh, std::uint32_t prim, glm::dvec2 s) const {
    const double d = DepthAt(mesh, prim, s);
    const double gx = DepthAt(mesh, prim, s + glm::dvec2(1.0, 0.0)) - d;
    const double gy = DepthAt(mesh, prim, s + glm::dvec2(0.0, 1.0)) - d;
    const double g = std::hypot(gx, gy);
    return std::isfinite(g) ? g : std::numeric_limits<double>::infinity();
  }

  // Distance from p to the boundary of the triangle's exact projection
  // (clipped to w >= near); infinite when nothing is in front of the eye.
  double DistanceToBoundary(std::uint32_t mesh, std::uint32_t prim, glm::dvec2 p) const {
    const auto v = Vertices(mesh, prim);
    std::vector<glm::dvec2> poly;
    const double near = scene_.camera.near;
    for (int k = 0; k < 3; ++k) {
      const glm::dvec3 a = v[k], b = v[(k + 1) % 3];
      const double wa = -a.z, wb = -b.z;
      if (wa >= near) poly.push_back(Project(a));
      if ((wa >= near) != (wb >= near))
        poly.push_back(Project(a + (near - wa) / (wb - wa) * (b - a)));
    }
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < poly.size(); ++k) {
      const glm::dvec2 a = poly[k], b = poly[(k + 1) % poly.size()];
      const glm::dvec2 ab = b - a;
      const double len2 = glm::dot(ab, ab);
      const double t = len2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
      best = std::min(best, glm::length(p - (a + t * ab)));
    }
    return best;
  }

 private:
  glm::dvec2 Project(const glm::dvec3& v) const {
    const double w = -v.z;
    return {(v.x / w / tan_x_ + 1.0) * 0.5 * scene_.width,
            (1.0 - v.y / w / tan_y_) * 0.5 * scene_.height};
  }

  const scene::Scene& scene_;
  DepthFormat format_;
  glm::dmat4 view_;
  double tan_x_ = 0.0, tan_y_ = 0.0;
};

// How far in front of d_ref (positive: nearer) stored depth d lies.
double Nearer(DepthFormat format, double d, double d_ref) {
  return format == DepthFormat::kF32Reversed ? d - d_ref : d_ref - d;
}

// Storage resolution of the truth's depth: 8 float spacings (Embree's
// single-precision t against a double plane), or 2 integer quanta.
double TieTolerance(DepthFormat format, double d) {
  const bool is_float = format == DepthFormat::kF32Reversed || format == DepthFormat::kF32;
  return (is_float ? 8.0 : 2.0) * DepthResolution(format, d);
}

struct Checker {
  const Geometry& geometry;
  const RenderOptions& options;
  const VisibilityBuffer& truth;
  double snap = 0.0;  // 2h·√2: both the edge's and a triangle's vertices move by h·√2

  compare::SampleClass Check(const visibility::EdgePiece& piece, int x, int y, int s,
                             double t) const;
};

compare::SampleClass Checker::Check(const visibility::EdgePiece& piece, int x, int y, int s,
                                    double t) const {
  const glm::dvec2 sp = truth.SamplePosition(x, y, s);
  const glm::dvec2 p = piece.a + t * (piece.b - piece.a);
  const double d_edge = piece.depth_a + t * (piece.depth_b - piece.depth_a);
  const DepthFormat format = options.depth;
  double d_ref = d_edge, gradient = 0.0;
  for (std::uint32_t face : {piece.prim, piece.other_prim}) {
    if (face == kNoHit || !geometry.Front(piece.mesh, face, options.front_face)) continue;
    const double d = geometry.DepthAt(piece.mesh, face, sp);
    if (std::isfinite(d) && Nearer(format, d, d_ref) > 0.0) d_ref = d;
    gradient = std::max(gradient, geometry.Gradient(piece.mesh, face, sp));
  }
  const std::size_t i = truth.Index(x, y, s);
  const std::uint32_t hit_mesh = truth.mesh_id[i], hit_prim = truth.prim_id[i];
  const bool adjacent =
      hit_mesh == piece.mesh && (hit_prim == piece.prim || hit_prim == piece.other_prim);
  const double tie = TieTolerance(format, d_ref);
  const bool nearer =
      hit_mesh != kNoHit && !adjacent && Nearer(format, truth.depth[i], d_ref) > tie;
  if (nearer != piece.visible) return compare::SampleClass::kAgree;
  // Explained near the piece's ends (a vertex, a clip point or a change of
  // visibility), or where the deciding triangle's boundary passes between
  // the edge point p and the sample.
  const double r = glm::length(sp - p) + snap;
  if (std::min(glm::length(p - piece.a), glm::length(p - piece.b)) <= r) {
    return compare::SampleClass::kEdge;
  }
  std::uint32_t z_mesh = hit_mesh, z_prim = hit_prim;
  if (!piece.visible) z_mesh = piece.occluder_mesh, z_prim = piece.occluder_prim;
  if (z_mesh == kNoHit) return compare::SampleClass::kUnexplained;
  if (geometry.DistanceToBoundary(z_mesh, z_prim, p) <= r ||
      (hit_mesh != kNoHit && geometry.DistanceToBoundary(hit_mesh, hit_prim, p) <= r)) {
    return compare::SampleClass::kEdge;
  }
  // A depth tie: the deciding surface is within the storage resolution plus
  // the depth change of the surfaces over the distance from p to the sample.
  gradient = std::max(gradient, geometry.Gradient(z_mesh, z_prim, sp));
  const double at_sample = std::abs(geometry.DepthAt(z_mesh, z_prim, sp) - d_ref);
  const double at_point = std::abs(geometry.DepthAt(z_mesh, z_prim, p) - d_edge);
  if (std::min(at_sample, at_point) <= tie + gradient * r) return compare::SampleClass::kDepthTie;
  return compare::SampleClass::kUnexplained;
}

}  // namespace

Verification VerifyHiddenLine(const scene::Scene& scene, const RenderOptions& options) {
  Verification v;
  const SamplePattern pattern = PatternOf(options);
  visibility::HiddenLines lines;
  {
    ScopedTimer timer(v.raster.stats, "frame");
    lines = visibility::ComputeHiddenLines(scene, options, pattern, v.raster.stats);
    visibility::DrawHiddenLines(lines, pattern, v.raster.visibility, v.raster.stats);
  }
  v.raster.stats.info["method"] = std::string(ToString(options.method));
  v.raster.stats.info["depth"] = std::string(ToString(options.depth));
  v.raster.stats.info["cull"] = CullToString(options.cull);
  const bool culls_backfaces = (options.cull & kCullBackface) != 0;
  {
    truth::Tracer tracer(scene, options, v.truth.stats);
    ScopedTimer trace_timer(v.truth.stats, "frame");
    tracer.Trace(pattern, culls_backfaces, v.truth.visibility, v.truth.stats);
  }
  v.truth.stats.counts["threads"] = ResolveThreads(options.threads);
  ScopedTimer compare_timer(v.stats, "compare");
  const Geometry geometry(scene, options.depth);
  const Checker checker{geometry, options, v.truth.visibility,
                        std::ldexp(1.0, -options.subpixel_bits) * std::sqrt(2.0)};
  compare::Report& r = v.report;
  r.classes.assign(v.truth.visibility.num_samples(), compare::SampleClass::kAgree);
  std::int64_t counts[5] = {0, 0, 0, 0, 0}, checked_visible = 0;
  for (const visibility::EdgePiece& piece : lines.pieces) {
    visibility::ForEachPieceSample(
        piece, scene.width, scene.height, pattern, [&](int x, int y, int s, double t) {
          const compare::SampleClass c = checker.Check(piece, x, y, s, t);
          ++counts[static_cast<int>(c)];
          checked_visible += piece.visible ? 1 : 0;
          compare::SampleClass& worst = r.classes[v.truth.visibility.Index(x, y, s)];
          worst = std::max(worst, c);
        });
  }
  using C = compare::SampleClass;
  r.agree = counts[static_cast<int>(C::kAgree)], r.edge = counts[static_cast<int>(C::kEdge)];
  r.depth_tie = counts[static_cast<int>(C::kDepthTie)];
  r.unexplained = counts[static_cast<int>(C::kUnexplained)];
  r.samples = r.agree + r.edge + r.depth_tie + r.unexplained;
  v.stats.Add("hidden_line.checked.visible", checked_visible);
  v.stats.Add("hidden_line.checked.hidden", r.samples - checked_visible);
  return v;
}

}  // namespace tessera::api::detail
