// Generator tests: determinism, triangle counts, closed and outward-wound
// sphere and cube (edge pairing, signed volume), the terrain height formula
// and upward winding, soup/sliver/degenerate shapes, checked geometrically.
#include <cmath>
#include <numbers>
#include <set>

#include "scene_test_util.h"

namespace tessera::scene {
namespace {

using testing::Position;

glm::dvec3 FaceNormal(const Mesh& m, std::size_t t) {
  const glm::dvec3 a = Position(m, m.indices[3 * t]), b = Position(m, m.indices[3 * t + 1]),
                   c = Position(m, m.indices[3 * t + 2]);
  return glm::cross(b - a, c - a);
}

TEST(SceneGenerate, DeterministicForEveryKind) {
  for (const char* kind :
       {"cube", "plane", "sphere", "soup", "terrain", "slivers", "degenerate", "sticks"}) {
    const GenerateSpec spec{kind, 3000, 42};
    testing::ExpectSameMesh(Generate(spec), Generate(spec));
  }
  // Random kinds depend on the seed.
  EXPECT_NE(Generate({"soup", 100, 1}).x, Generate({"soup", 100, 2}).x);
}

TEST(SceneGenerate, TriangleCountsAreCloseToTheRequest) {
  for (std::int64_t requested : {12, 100, 999, 20000, 100000}) {
    for (const char* kind : {"sphere", "terrain"}) {
      const double got = static_cast<double>(Generate({kind, requested, 1}).num_triangles());
      EXPECT_NEAR(got, requested, 0.05 * requested + 8) << kind << " " << requested;
    }
    EXPECT_EQ(Generate({"soup", requested, 1}).num_triangles(), std::size_t(requested));
  }
  EXPECT_EQ(Generate({"cube", 0, 1}).num_triangles(), 12u);
  EXPECT_EQ(Generate({"cube", 0, 1}).num_vertices(), 8u);
  EXPECT_EQ(Generate({"plane", 0, 1}).num_triangles(), 2u);
  EXPECT_EQ(Generate({"terrain", 2 * 1024 * 1024, 1}).num_vertices(), 1025u * 1025u);
}

TEST(SceneGenerate, CubeAndSpheresAreWatertightAndOutward) {
  const Mesh cube = Generate({"cube", 0, 1});
  EXPECT_TRUE(testing::IsWatertight(cube));
  EXPECT_NEAR(testing::SignedVolume(cube), 1.0, 1e-6);
  for (std::size_t t = 0; t < cube.num_triangles(); ++t) {
    const glm::dvec3 n = FaceNormal(cube, t);
    const glm::dvec3 centre = (Position(cube, cube.indices[3 * t]) +
                               Position(cube, cube.indices[3 * t + 1]) +
                               Position(cube, cube.indices[3 * t + 2])) / 3.0;
    EXPECT_GT(glm::dot(n, centre), 0.0) << "triangle " << t << " faces inward";
  }
  for (double x : cube.x) EXPECT_EQ(std::fabs(x), 0.5);
  for (std::int64_t t : {6, 50, 2000, 20000}) {
    const Mesh sphere = Generate({"sphere", t, 1});
    EXPECT_TRUE(testing::IsWatertight(sphere)) << t;
    const double volume = testing::SignedVolume(sphere);
    EXPECT_GT(volume, 0.0);
    EXPECT_LT(volume, 4.0 / 3.0 * std::numbers::pi);
    // The inscribed polyhedron's volume deficit shrinks like 1/S² ~ 4/t.
    if (t >= 2000) {
      EXPECT_NEAR(volume / (4.0 / 3.0 * std::numbers::pi), 1.0, 40.0 / t);
    }
    for (std::size_t v = 0; v < sphere.num_vertices(); ++v) {
      EXPECT_NEAR(glm::length(Position(sphere, v)), 1.0, 1e-6);
      EXPECT_EQ(sphere.nx[v], sphere.x[v]);
    }
    // No two vertices coincide: the seam and poles are shared, not doubled.
    std::set<std::tuple<float, float, float>> unique;
    for (std::size_t v = 0; v < sphere.num_vertices(); ++v) {
      unique.insert({sphere.x[v], sphere.y[v], sphere.z[v]});
    }
    EXPECT_EQ(unique.size(), sphere.num_vertices());
  }
}

TEST(SceneGenerate, TerrainFollowsTheHeightFormulaAndFacesUp) {
  const Mesh m = Generate({"terrain", 2 * 64 * 64, 1});
  ASSERT_EQ(m.num_vertices(), 65u * 65u);
  ASSERT_EQ(m.num_triangles(), 2u * 64 * 64);
  for (std::size_t v = 0; v < m.num_vertices(); ++v) {
    const double x = m.x[v], z = m.z[v];
    ASSERT_GE(x, -1.0);
    ASSERT_LE(x, 1.0);
    const double y = 0.1 * std::sin(7 * x) * std::cos(5 * z) + 0.05 * std::sin(23 * x + 11 * z);
    EXPECT_NEAR(m.y[v], y, 2e-6);
    EXPECT_GT(m.ny[v], 0.0f);
  }
  EXPECT_EQ(m.x.front(), -1.0f);
  EXPECT_EQ(m.z.back(), 1.0f);
  for (std::size_t t = 0; t < m.num_triangles(); ++t) {
    const glm::dvec3 n = FaceNormal(m, t);
    EXPECT_GT(n.y, 0.0) << "triangle " << t << " is not counter-clockwise from +y";
    // The analytic vertex normal agrees with the facet at this resolution.
    const std::uint32_t v = m.indices[3 * t];
    EXPECT_GT(glm::dot(glm::normalize(n), glm::dvec3(m.nx[v], m.ny[v], m.nz[v])), 0.8);
  }
}

TEST(SceneGenerate, SoupIsIndependentSmallEquilateralTriangles) {
  const Mesh m = Generate({"soup", 2000, 1});
  ASSERT_EQ(m.num_vertices(), 3u * 2000);
  for (std::size_t t = 0; t < m.num_triangles(); ++t) {
    for (int k = 0; k < 3; ++k) EXPECT_EQ(m.indices[3 * t + k], 3 * t + k);
    const glm::dvec3 a = Position(m, 3 * t), b = Position(m, 3 * t + 1), c = Position(m, 3 * t + 2);
    for (double edge : {glm::length(b - a), glm::length(c - b), glm::length(a - c)}) {
      EXPECT_NEAR(edge, 0.02, 1e-6);
    }
    const glm::dvec3 centre = (a + b + c) / 3.0;
    for (int axis = 0; axis < 3; ++axis) EXPECT_LE(std::fabs(centre[axis]), 1.0);
    // The stored normal is the winding's normal.
    const glm::dvec3 n = glm::normalize(glm::cross(b - a, c - a));
    EXPECT_GT(glm::dot(n, glm::dvec3(m.nx[3 * t], m.ny[3 * t], m.nz[3 * t])), 0.999);
  }
}

TEST(SceneGenerate, SticksAreClosedThinBoxesFacingOutward) {
  const Mesh m = Generate({"sticks", 600, 5});
  ASSERT_EQ(m.num_triangles(), 600u);
  for (std::size_t box = 0; box < 50; ++box) {
    // 12 triangles over 8 vertices: closed when the signed volume (the sum
    // of the tetrahedra from a corner) is positive, the faces outward, and
    // thin: volume over length² below the largest cross-section.
    double volume = 0.0;
    const glm::dvec3 o = Position(m, m.indices[36 * box]);
    double longest = 0.0;
    for (std::size_t t = 12 * box; t < 12 * box + 12; ++t) {
      const glm::dvec3 a = Position(m, m.indices[3 * t]) - o,
                       b = Position(m, m.indices[3 * t + 1]) - o,
                       c = Position(m, m.indices[3 * t + 2]) - o;
      volume += glm::dot(a, glm::cross(b, c)) / 6.0;
      longest = std::max({longest, glm::length(a), glm::length(b), glm::length(c)});
    }
    EXPECT_GT(volume, 0.0) << box;
    // Cross-section at most 0.03 × 0.045 over a length of at least 0.25.
    EXPECT_LT(volume, 0.03 * 0.045 * longest) << box;
    EXPECT_GT(longest, 0.25) << box;
  }
  // Legs of three boxes that interpenetrate at their joints: a box's first
  // end (vertices 8k..8k+3) lies before the previous box's last end
  // (8k-4..8k-1) along its axis.
  const auto centre = [&](std::size_t first) {
    glm::dvec3 c(0.0);
    for (std::size_t v = first; v < first + 4; ++v) c += Position(m, static_cast<std::uint32_t>(v));
    return c / 4.0;
  };
  for (std::size_t box = 1; box < 50; ++box) {
    if (box % 3 == 0) continue;  // a new leg
    const glm::dvec3 start = centre(8 * box), finish = centre(8 * box + 4);
    const glm::dvec3 previous_end = centre(8 * box - 4);
    EXPECT_GT(glm::dot(previous_end - start, glm::normalize(finish - start)), 0.0) << box;
  }
}

TEST(SceneGenerate, SliversHaveHugeAspectAndTinyArea) {
  const Mesh m = Generate({"slivers", 500, 3});
  for (std::size_t t = 0; t < m.num_triangles(); ++t) {
    const glm::dvec3 a = Position(m, m.indices[3 * t]), b = Position(m, m.indices[3 * t + 1]),
                     c = Position(m, m.indices[3 * t + 2]);
    const double area = 0.5 * glm::length(glm::cross(b - a, c - a));
    const double longest = std::max({glm::length(b - a), glm::length(c - b), glm::length(a - c)});
    const double aspect = longest * longest / (2.0 * area);  // longest edge / height
    EXPECT_GT(aspect, 5e5) << t;
    EXPECT_LT(aspect, 2e6) << t;
    EXPECT_GT(FaceNormal(m, t).z, 0.0);
    // At 33 px per unit (the slivers scene) the area stays below 1e-3 px².
    EXPECT_LT(area * 33.0 * 33.0, 1e-3);
  }
}

TEST(SceneGenerate, DegenerateTrianglesHaveZeroArea) {
  const Mesh m = Generate({"degenerate", 400, 5});
  ASSERT_EQ(m.num_triangles(), 400u);
  int repeated = 0;
  for (std::size_t t = 0; t < m.num_triangles(); ++t) {
    EXPECT_EQ(glm::length(FaceNormal(m, t)), 0.0) << t;
    const std::uint32_t* i = &m.indices[3 * t];
    repeated += i[0] == i[1] || i[1] == i[2] || i[0] == i[2];
  }
  EXPECT_GT(repeated, 0);
  EXPECT_LT(repeated, 400);
}

TEST(SceneGenerate, PlaneFacesPlusZ) {
  const Mesh m = Generate({"plane", 0, 1});
  for (std::size_t t = 0; t < m.num_triangles(); ++t) EXPECT_GT(FaceNormal(m, t).z, 0.0);
  EXPECT_NEAR(0.5 * (glm::length(FaceNormal(m, 0)) + glm::length(FaceNormal(m, 1))), 1.0, 1e-9);
}

TEST(SceneGenerate, BadSpecsAreErrors) {
  EXPECT_ERROR(Generate({"sphear", 10, 1}), "unknown generate kind 'sphear'", "sphere");
  EXPECT_ERROR(Generate({"sphere", -5, 1}), "triangles");
  EXPECT_ERROR(Generate({"soup", std::int64_t{1} << 40, 1}), "triangles");
}

}  // namespace
}  // namespace tessera::scene
