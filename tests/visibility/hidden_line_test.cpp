// Hidden-line removal: edge classification on a cube derived from its
// geometry, the hidden interval of an edge behind a quad computed
// analytically, random scenes against an independent oracle (a ray from the
// eye to points sampled densely on every piece, intersected with every
// triangle in double), the edge image's coverage rule against brute force,
// degenerate input, SVG determinism and verification against Embree.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>
#include <unistd.h>

#include "visibility/method_check.h"
#include "visibility/visibility.h"

namespace tessera {
namespace {

RenderOptions HiddenLine() {
  RenderOptions o;
  o.method = Method::kHiddenLine;
  return o;
}

visibility::HiddenLines Lines(const scene::Scene& scene, const RenderOptions& o, Stats& stats) {
  return visibility::ComputeHiddenLines(scene, o, api::PatternOf(o), stats);
}

// The test's own projection (screen pixels, y down) of a world point.
glm::dvec3 WorldToScreen(const scene::Scene& scene, const glm::dvec3& p) {
  const test::CameraBasis b = test::Basis(scene);
  const glm::dvec3 r = p - b.eye;
  const double w = glm::dot(r, b.forward);
  const double x = glm::dot(r, b.right) / (w * b.tan_x);
  const double y = glm::dot(r, b.up) / (w * b.tan_y);
  return {(x + 1.0) * 0.5 * scene.width, (1.0 - y) * 0.5 * scene.height, w};
}

// A unit cube centred at the origin with 24 vertices (4 per face, as meshes
// with per-face normals are stored), outward counter-clockwise faces.
scene::Mesh SplitCube() {
  std::vector<glm::dvec3> v;
  std::vector<std::uint32_t> idx;
  for (int axis = 0; axis < 3; ++axis) {
    for (double sign : {-1.0, 1.0}) {
      glm::dvec3 n(0.0), u(0.0), w(0.0);
      n[axis] = sign;
      u[(axis + 1) % 3] = 1.0;
      w[(axis + 2) % 3] = 1.0;
      if (sign < 0) std::swap(u, w);  // keeps u × w = n
      const auto base = static_cast<std::uint32_t>(v.size());
      for (const auto& c :
           {glm::dvec2(-1, -1), glm::dvec2(1, -1), glm::dvec2(1, 1), glm::dvec2(-1, 1)}) {
        v.push_back(0.5 * (n + c.x * u + c.y * w));
      }
      idx.insert(idx.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    }
  }
  return test::MakeMesh(v, idx);
}

TEST(HiddenLine, CubeEdgesFollowFromItsGeometry) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int view = 0; view < 8; ++view) {
    const glm::dvec3 eye = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng))) * 3.0;
    scene::Scene scene = test::MakeScene(160, 120, eye, {0.0, 0.0, 0.0});
    test::AddInstance(scene, SplitCube());
    // Face with outward normal n is seen from the eye when n · eye > 1/2;
    // each of the 12 cube edges joins two faces of different axes.
    int silhouette = 0, crease = 0;
    for (int a = 0; a < 3; ++a) {
      for (int b = a + 1; b < 3; ++b) {
        for (double sa : {-1.0, 1.0}) {
          for (double sb : {-1.0, 1.0}) {
            const bool va = sa * eye[a] > 0.5, vb = sb * eye[b] > 0.5;
            (va != vb ? silhouette : crease)++;
          }
        }
      }
    }
    Stats stats;
    const visibility::HiddenLines lines = Lines(scene, HiddenLine(), stats);
    EXPECT_EQ(stats.counts.at("hidden_line.silhouette"), silhouette) << "view " << view;
    EXPECT_EQ(stats.counts.at("hidden_line.crease"), crease) << "view " << view;
    EXPECT_EQ(stats.counts.at("hidden_line.boundary"), 0);  // welded: the cube is closed
    EXPECT_EQ(lines.num_edges, 12);
    // An edge is visible where one of its faces is seen (the cube is convex).
    const scene::Mesh& mesh = scene.meshes[0];
    for (const visibility::EdgePiece& p : lines.pieces) {
      const auto normal = [&](std::uint32_t prim) {
        const auto at = [&](int k) {
          const std::uint32_t i = mesh.indices[3 * prim + k];
          return glm::dvec3(mesh.x[i], mesh.y[i], mesh.z[i]);
        };
        return glm::normalize(glm::cross(at(1) - at(0), at(2) - at(0)));
      };
      const bool seen =
          glm::dot(normal(p.prim), eye) > 0.5 || glm::dot(normal(p.other_prim), eye) > 0.5;
      if (seen != p.visible) {
        // Only a sliver at a silhouette vertex, within the snapping band.
        EXPECT_LT(glm::length(p.b - p.a), 0.05) << "view " << view << " edge " << p.edge;
      }
    }
  }
}

TEST(HiddenLine, EdgeBehindAQuadIsHiddenOnTheAnalyticInterval) {
  // Rear quad x in [0, 1], y in [-0.5, 0.5] at z = -3; front quad x, y in
  // [-0.4, 0.4] x [-0.3, 0.3] at z = -2. The rear quad's left edge (x = 0)
  // is hidden between the screen rows of the front quad's top and bottom.
  scene::Scene scene = test::OriginScene(200, 150);
  const auto quad = [&](double x0, double x1, double y0, double y1, double z) {
    test::AddInstance(scene, test::MakeMesh({{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}},
                                            {0, 1, 2, 0, 2, 3}));
  };
  quad(0.0, 1.0, -0.5, 0.5, -3.0);
  quad(-0.4, 0.4, -0.3, 0.3, -2.0);
  Stats stats;
  const visibility::HiddenLines lines = Lines(scene, HiddenLine(), stats);
  EXPECT_EQ(stats.counts.at("hidden_line.boundary"), 8);
  const double top = WorldToScreen(scene, {0.0, 0.3, -2.0}).y;
  const double bottom = WorldToScreen(scene, {0.0, -0.3, -2.0}).y;
  const double left_x = WorldToScreen(scene, {0.0, 0.0, -3.0}).x;
  // Snapping moves each vertex by at most 2^-9 px per axis (8 sub-pixel bits).
  const double tol = 2.0 * std::ldexp(1.0, -9);
  double hidden_length = 0.0;
  for (const visibility::EdgePiece& p : lines.pieces) {
    if (p.visible) continue;
    EXPECT_EQ(p.mesh, 0u);
    EXPECT_EQ(p.occluder_mesh, 1u);
    EXPECT_NEAR(p.a.x, left_x, tol);
    EXPECT_NEAR(p.b.x, left_x, tol);
    EXPECT_GE(std::min(p.a.y, p.b.y), top - tol);
    EXPECT_LE(std::max(p.a.y, p.b.y), bottom + tol);
    hidden_length += glm::length(p.b - p.a);
  }
  EXPECT_NEAR(hidden_length, bottom - top, 2.0 * tol);
}

// Möller-Trumbore: distance along the unit ray to the triangle, or -1.
double RayHit(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& a, const glm::dvec3& b,
              const glm::dvec3& c) {
  const glm::dvec3 e1 = b - a, e2 = c - a, p = glm::cross(d, e2);
  const double det = glm::dot(e1, p);
  if (std::abs(det) < 1e-300) return -1.0;
  const glm::dvec3 s = o - a, q = glm::cross(s, e1);
  const double u = glm::dot(s, p) / det, v = glm::dot(d, q) / det;
  if (u < 0.0 || v < 0.0 || u + v > 1.0) return -1.0;
  return glm::dot(e2, q) / det;
}

struct WorldTriangle {
  glm::dvec3 v[3];
  glm::dvec2 screen[3];
  std::uint32_t mesh, prim;
};

std::vector<WorldTriangle> WorldTriangles(const scene::Scene& scene) {
  std::vector<WorldTriangle> out;
  for (std::uint32_t m = 0; m < scene.instances.size(); ++m) {
    const scene::Instance& inst = scene.instances[m];
    const scene::Mesh& mesh = scene.meshes[inst.mesh];
    for (std::uint32_t t = 0; t < mesh.num_triangles(); ++t) {
      WorldTriangle w{{}, {}, m, t};
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t i = mesh.indices[3 * t + k];
        w.v[k] = glm::dvec3(inst.model * glm::dvec4(mesh.x[i], mesh.y[i], mesh.z[i], 1.0));
        w.screen[k] = glm::dvec2(WorldToScreen(scene, w.v[k]));
      }
      out.push_back(w);
    }
  }
  return out;
}

// Distance in pixels from screen point p to the boundary of a triangle's projection.
double BoundaryDistance(const WorldTriangle& t, glm::dvec2 p) {
  double best = INFINITY;
  for (int k = 0; k < 3; ++k) {
    const glm::dvec2 a = t.screen[k], ab = t.screen[(k + 1) % 3] - a;
    const double s = std::clamp(glm::dot(p - a, ab) / glm::dot(ab, ab), 0.0, 1.0);
    best = std::min(best, glm::length(p - (a + s * ab)));
  }
  return best;
}

struct OracleResult {
  std::int64_t points = 0, agree = 0, tolerated = 0, unexplained = 0;
  std::string first;
};

// Points every 0.2 px along every piece; each is unprojected to the world
// (depth from the piece's 1/w) and a ray from the eye to it is tested
// against every triangle but the edge's own faces. A disagreement is
// tolerated within τ = 4·2^-9·√2 px (both snaps, twice) of a piece end or
// of the boundary of the triangle that decides it, or at a relative depth
// tie below 1e-7 (snapped points leave the exact edge by up to h·√2).
OracleResult CheckWithOracle(const scene::Scene& scene, const visibility::HiddenLines& lines) {
  const std::vector<WorldTriangle> tris = WorldTriangles(scene);
  const glm::dvec3 eye = scene.camera.eye;
  const double tau = 4.0 * std::ldexp(1.0, -9) * std::sqrt(2.0);
  OracleResult r;
  for (const visibility::EdgePiece& piece : lines.pieces) {
    const double len = glm::length(piece.b - piece.a);
    const int n = static_cast<int>(len / 0.2) + 1;
    for (int k = 0; k <= n; ++k) {
      const double t = static_cast<double>(k) / n;
      const glm::dvec2 p = piece.a + t * (piece.b - piece.a);
      const double w = 1.0 / (piece.inv_w_a + t * (piece.inv_w_b - piece.inv_w_a));
      const glm::dvec3 world = test::ScreenToWorld(scene, p, w);
      const glm::dvec3 dir = glm::normalize(world - eye);
      const double dist = glm::length(world - eye);
      bool occluded = false, tie = false, near_boundary = false;
      for (const WorldTriangle& tri : tris) {
        if (tri.mesh == piece.mesh && (tri.prim == piece.prim || tri.prim == piece.other_prim)) {
          continue;
        }
        const bool near_it = BoundaryDistance(tri, p) <= tau;
        const double h = RayHit(eye, dir, tri.v[0], tri.v[1], tri.v[2]);
        if (h > 0.0 && std::abs(h - dist) <= 1e-7 * dist) tie = true;
        if (h > 0.0 && h < dist * (1.0 - 1e-7)) {
          occluded = true;
          near_boundary = near_boundary || near_it;
        } else if (near_it) {
          near_boundary = true;  // might cover p once snapped
        }
      }
      ++r.points;
      if (occluded != piece.visible) {
        ++r.agree;
      } else if (std::min(glm::length(p - piece.a), glm::length(p - piece.b)) <= tau ||
                 near_boundary || tie) {
        ++r.tolerated;
      } else {
        if (r.unexplained++ == 0) {
          r.first = "piece of edge " + std::to_string(piece.edge) + " at (" + std::to_string(p.x) +
                    ", " + std::to_string(p.y) + ") visible " + std::to_string(piece.visible);
        }
      }
    }
  }
  return r;
}

TEST(HiddenLine, RandomScenesAgreeWithARayOracle) {
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    scene::Scene scene = test::RandomTriangles(seed, 16, 0.5, 120);
    if (seed % 2 == 0) {  // and a closed mesh among them: silhouettes
      glm::dmat4 model(1.0);
      model[3] = glm::dvec4(0.1, 0.0, -3.0, 1.0);
      test::AddInstance(scene, test::UvSphere(6, 10, 0.5), model);
    }
    RenderOptions o = HiddenLine();
    o.depth = seed % 3 == 0 ? DepthFormat::kF32 : DepthFormat::kF32Reversed;
    Stats stats;
    const visibility::HiddenLines lines = Lines(scene, o, stats);
    const OracleResult r = CheckWithOracle(scene, lines);
    EXPECT_EQ(r.unexplained, 0) << "seed " << seed << ": " << r.first;
    EXPECT_GT(r.points, 1000);
    EXPECT_LT(r.tolerated, r.points / 50)
        << "seed " << seed << ": " << r.tolerated << " of " << r.points;
    EXPECT_GT(stats.counts.at("hidden_line.pieces.hidden"), 0) << "seed " << seed;
  }
}

TEST(HiddenLine, PieceSamplesFollowTheHalfPixelRule) {
  // Brute force over every sample: covered iff its major coordinate lies in
  // the piece's closed range and its minor one within [-1/2, 1/2) of the line.
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-4.0, 36.0);
  const SamplePattern pattern = *SamplePattern::Standard(4);
  for (int trial = 0; trial < 200; ++trial) {
    visibility::EdgePiece p;
    p.a = {u(rng), u(rng)};
    p.b = trial % 5 == 0 ? glm::dvec2(p.a.x + 7.0, p.a.y) : glm::dvec2(u(rng), u(rng));
    std::vector<int> got(32 * 24 * 4, 0);
    visibility::ForEachPieceSample(
        p, 32, 24, pattern, [&](int x, int y, int s, double) { ++got[(y * 32 + x) * 4 + s]; });
    const glm::dvec2 d = p.b - p.a;
    const int major = std::abs(d.x) >= std::abs(d.y) ? 0 : 1;
    for (int y = 0; y < 24; ++y) {
      for (int x = 0; x < 32; ++x) {
        for (int s = 0; s < 4; ++s) {
          const glm::dvec2 sp = glm::dvec2(x, y) + pattern.offsets[s];
          const double t = (sp[major] - p.a[major]) / d[major];
          const double line = p.a[1 - major] + t * d[1 - major];
          const bool want =
              t >= 0.0 && t <= 1.0 && sp[1 - major] >= line - 0.5 && sp[1 - major] < line + 0.5;
          ASSERT_EQ(got[(y * 32 + x) * 4 + s], want ? 1 : 0)
              << "trial " << trial << " sample " << x << "," << y << "," << s;
        }
      }
    }
  }
}

TEST(HiddenLine, DegenerateInputIsHandled) {
  scene::Scene scene = test::OriginScene(96, 72);
  test::AddTriangles(scene, {
                                // zero-area (collinear) and a repeated vertex: no edges
                                {-0.5, 0.0, -3.0},
                                {0.0, 0.0, -3.0},
                                {0.5, 0.0, -3.0},
                                {0.2, 0.2, -2.0},
                                {0.2, 0.2, -2.0},
                                {0.4, 0.5, -2.5},
                            });
  // A large quad with a small triangle lying on it (its edges on the face)
  // and a T-junction: the small triangle's vertex on the quad's diagonal.
  test::AddInstance(
      scene,
      test::MakeMesh({{-0.8, -0.6, -3.0}, {0.8, -0.6, -3.0}, {0.8, 0.6, -3.0}, {-0.8, 0.6, -3.0}},
                     {0, 1, 2, 0, 2, 3}));
  test::AddTriangles(scene, {{0.0, 0.0, -3.0}, {0.3, 0.0, -3.0}, {0.3, 0.3, -3.0}});
  // Edge-on: its plane passes through the eye.
  test::AddTriangles(scene, {{0.0, -0.5, -2.0}, {0.0, 0.5, -2.0}, {0.0, 0.0, -4.0}});
  // A T-junction in one mesh: two triangles meet the long edge of a third at
  // its midpoint, so no edge is shared and the collinear edges all show.
  test::AddInstance(scene, test::MakeMesh({{-0.6, 0.7, -2.5},
                                           {0.6, 0.7, -2.5},
                                           {0.0, 0.95, -2.5},
                                           {0.0, 0.7, -2.5},
                                           {-0.3, 0.5, -2.5},
                                           {0.3, 0.5, -2.5}},
                                          {0, 1, 2, 0, 4, 3, 3, 5, 1}));
  Stats stats;
  const visibility::HiddenLines lines = Lines(scene, HiddenLine(), stats);
  double on_face_hidden = 0.0, quad_hidden = 0.0, t_hidden = 0.0;
  for (const visibility::EdgePiece& p : lines.pieces) {
    EXPECT_NE(p.mesh, 0u) << "degenerate triangles have no edges";
    const double len = glm::length(p.b - p.a);
    if (p.mesh == 2 && !p.visible) on_face_hidden += len;
    if (p.mesh == 1 && !p.visible) quad_hidden += len;
    if (p.mesh == 4 && !p.visible) t_hidden += len;
  }
  EXPECT_LT(on_face_hidden, 0.05);  // coplanar with the quad: not hidden by it
  EXPECT_LT(quad_hidden, 0.05);     // only the edge-on triangle is in front of it, and not on it
  EXPECT_LT(t_hidden, 0.05);        // in front of everything else
  EXPECT_EQ(stats.counts.at("hidden_line.boundary"), 4 + 3 + 3 + 9);
  // Non-finite input is an Error, not a crash.
  scene::Scene bad = test::OriginScene(32, 24);
  test::AddTriangles(bad, {{0.0, 0.0, -3.0}, {NAN, 0.0, -3.0}, {0.0, 1.0, -3.0}});
  Stats s2;
  EXPECT_THROW(Lines(bad, HiddenLine(), s2), Error);
}

TEST(HiddenLine, EdgeImageAndSvgAreDeterministic) {
  scene::Scene scene = test::MakeScene(120, 90, {1.7, 1.2, 2.6}, {0.0, 0.0, 0.0});
  test::AddInstance(scene, SplitCube());
  const api::Frame a = api::Renderer(HiddenLine()).Render(scene);
  RenderOptions one_thread = HiddenLine();
  one_thread.threads = 1;
  const api::Frame b = api::Renderer(one_thread).Render(scene);
  EXPECT_EQ(a.visibility.mesh_id, b.visibility.mesh_id);
  EXPECT_EQ(a.visibility.depth, b.visibility.depth);
  std::int64_t covered = 0;
  for (std::uint32_t id : a.visibility.mesh_id) covered += id != kNoHit ? 1 : 0;
  EXPECT_LE(covered, a.stats.counts.at("samples.written"));  // nearer pieces overwrite
  EXPECT_GT(covered, 100);
  const auto dir =
      std::filesystem::temp_directory_path() /
      ("tessera_hidden_line_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto read = [](const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  Stats s1, s2;
  api::WriteHiddenLineSvg(dir / "a.svg", scene, HiddenLine(), s1);
  api::WriteHiddenLineSvg(dir / "b.svg", scene, one_thread, s2);
  const std::string svg = read(dir / "a.svg");
  EXPECT_EQ(svg, read(dir / "b.svg"));
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);  // the hidden back edges
  EXPECT_EQ(svg.rfind("</svg>\n"), svg.size() - 7);
  EXPECT_THROW(api::WriteHiddenLineSvg(dir / "c.png", scene, HiddenLine(), s1), Error);
  std::filesystem::remove_all(dir);
}

TEST(HiddenLine, VerifiesAgainstEmbreeWithNothingUnexplained) {
  scene::Scene cube = test::MakeScene(160, 120, {1.7, 1.2, 2.6}, {0.0, 0.0, 0.0});
  test::AddInstance(cube, SplitCube());
  scene::Scene spheres = test::MakeScene(160, 120, {0.3, 0.5, 3.0}, {0.0, 0.0, 0.0});
  test::AddInstance(spheres, test::UvSphere(12, 18, 0.8));
  glm::dmat4 shifted(1.0);
  shifted[3] = glm::dvec4(0.6, 0.1, -0.4, 1.0);
  test::AddInstance(spheres, test::UvSphere(10, 14, 0.7), shifted);
  for (const scene::Scene* scene : {&cube, &spheres}) {
    for (int samples : {1, 4}) {
      RenderOptions o = HiddenLine();
      o.samples = samples;
      const api::Verification v = api::Verify(*scene, o);
      EXPECT_EQ(v.report.unexplained, 0) << test::Describe(v.report);
      EXPECT_GT(v.report.agree, v.report.samples * 9 / 10) << test::Describe(v.report);
      EXPECT_GT(v.stats.counts.at("hidden_line.checked.hidden"), 0);
      EXPECT_EQ(v.report.classes.size(), v.truth.visibility.num_samples());
      const nlohmann::json report = api::ReportJson(v, *scene, o);
      EXPECT_EQ(report["unexplained"], 0);
      EXPECT_EQ(report["samples"], v.report.samples);
      EXPECT_EQ(report["raster"]["hidden_line"]["edges"],
                v.raster.stats.counts.at("hidden_line.edges"));
    }
  }
}

}  // namespace
}  // namespace tessera
