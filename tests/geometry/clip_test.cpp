// Homogeneous Sutherland-Hodgman: vertices on the plane, inside/outside,
// the near plane with vertices behind the eye, barycentric bookkeeping,
// plane order, and a point-sampling oracle on random triangles.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "geometry/geometry.h"

namespace tessera::geometry {
namespace {

std::vector<ClipVertex> Triangle(glm::dvec4 a, glm::dvec4 b, glm::dvec4 c) {
  return {{a, {1, 0, 0}}, {b, {0, 1, 0}}, {c, {0, 0, 1}}};
}

// Twice the signed area of the polygon's (x, y) (shoelace).
double Area2(const std::vector<ClipVertex>& p) {
  double sum = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const glm::dvec4& a = p[i].position;
    const glm::dvec4& b = p[(i + 1) % p.size()].position;
    sum += a.x * b.y - a.y * b.x;
  }
  return sum;
}

void ExpectNoRepeatedVertices(const std::vector<ClipVertex>& p) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      EXPECT_NE(p[i].position, p[j].position) << "vertices " << i << " and " << j;
    }
  }
}

// Each output vertex must be the original triangle interpolated with its bary.
void ExpectBaryReproducesPositions(const std::vector<ClipVertex>& original,
                                   const std::vector<ClipVertex>& clipped) {
  for (const ClipVertex& v : clipped) {
    const glm::dvec4 p = v.bary.x * original[0].position + v.bary.y * original[1].position +
                         v.bary.z * original[2].position;
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(p[k], v.position[k], 1e-12 * (1 + std::abs(p[k])));
    EXPECT_NEAR(v.bary.x + v.bary.y + v.bary.z, 1.0, 1e-14);
  }
}

const ClipPlane kXPositive(glm::dvec4(1, 0, 0, 0));  // x >= 0

TEST(Geometry, FullyInsideIsUnchanged) {
  const auto tri = Triangle({1, 0, 0, 1}, {2, 1, 0, 1}, {1, 2, 0, 1});
  std::vector<ClipVertex> out;
  ClipPolygonToPlane(tri, kXPositive, out);
  ASSERT_EQ(out.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(out[i].position, tri[i].position);
    EXPECT_EQ(out[i].bary, tri[i].bary);
  }
}

TEST(Geometry, FullyOutsideIsEmpty) {
  auto tri = Triangle({-1, 0, 0, 1}, {-2, 1, 0, 1}, {-1, 2, 0, 1});
  std::vector<ClipVertex> out;
  ClipPolygonToPlane(tri, kXPositive, out);
  EXPECT_TRUE(out.empty());
  std::vector<ClipVertex> scratch;
  const ClipPlane planes[] = {kXPositive};
  EXPECT_FALSE(ClipPolygon(tri, planes, scratch));
  EXPECT_TRUE(tri.empty());
}

TEST(Geometry, VertexOnPlaneIsKeptOnce) {
  // Vertex 0 on the plane, 1 inside, 2 outside: on-plane vertex, inside
  // vertex, one intersection.
  const auto tri = Triangle({0, 0, 0, 1}, {1, 1, 0, 1}, {-1, 1, 0, 1});
  for (int rotation = 0; rotation < 3; ++rotation) {
    std::vector<ClipVertex> rotated;
    for (int i = 0; i < 3; ++i) rotated.push_back(tri[(i + rotation) % 3]);
    std::vector<ClipVertex> out;
    ClipPolygonToPlane(rotated, kXPositive, out);
    ASSERT_EQ(out.size(), 3u) << "rotation " << rotation;
    ExpectNoRepeatedVertices(out);
    int on_plane = 0;
    for (const ClipVertex& v : out) on_plane += v.position.x == 0.0;
    EXPECT_EQ(on_plane, 2);  // the original vertex and the intersection (0, 1)
    ExpectBaryReproducesPositions(tri, out);  // bary refer to tri's vertices
  }
}

TEST(Geometry, EdgeOnPlaneLeavesNoArea) {
  // Two vertices on the plane, the third outside: a segment remains.
  auto tri = Triangle({0, 0, 0, 1}, {0, 1, 0, 1}, {-1, 0.5, 0, 1});
  std::vector<ClipVertex> out;
  ClipPolygonToPlane(tri, kXPositive, out);
  EXPECT_EQ(out.size(), 2u);
  ExpectNoRepeatedVertices(out);
  std::vector<ClipVertex> scratch;
  const ClipPlane planes[] = {kXPositive};
  EXPECT_FALSE(ClipPolygon(tri, planes, scratch));
  // With the third vertex inside, the triangle is untouched.
  auto inside = Triangle({0, 0, 0, 1}, {0, 1, 0, 1}, {1, 0.5, 0, 1});
  const auto copy = inside;
  EXPECT_TRUE(ClipPolygon(inside, planes, scratch));
  ASSERT_EQ(inside.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(inside[i].position, copy[i].position);
}

TEST(Geometry, NearPlaneWithVertexBehindTheEye) {
  // near: w >= n, affine in clip space. Vertex 2 is behind the eye (w < 0).
  const double n = 0.1;
  const ClipPlane near(glm::dvec4(0, 0, 0, 1), -n);
  const auto tri = Triangle({-1, -1, 0.5, 2}, {1, -1, 0.5, 3}, {0, 1, -0.5, -1});
  std::vector<ClipVertex> out;
  ClipPolygonToPlane(tri, near, out);
  ASSERT_EQ(out.size(), 4u);
  ExpectNoRepeatedVertices(out);
  ExpectBaryReproducesPositions(tri, out);
  int on_near = 0;
  for (const ClipVertex& v : out) {
    EXPECT_GE(v.position.w, n - 1e-15);
    on_near += std::abs(v.position.w - n) < 1e-15;
  }
  EXPECT_EQ(on_near, 2);
}

TEST(Geometry, SharedEdgeClipsToIdenticalPoints) {
  // Two triangles share the edge a-b, walked in opposite directions.
  const glm::dvec4 a(-1, 0.3, 0, 1), b(2, -0.7, 0, 1);
  const auto t1 = Triangle(a, b, {0.5, 2, 0, 1});
  const auto t2 = Triangle(b, a, {0.5, -3, 0, 1});
  std::vector<ClipVertex> o1, o2;
  ClipPolygonToPlane(t1, kXPositive, o1);
  ClipPolygonToPlane(t2, kXPositive, o2);
  // The crossing of a-b (at y = 0.3 - 0.7/3 on x = 0) appears in both
  // outputs, bit for bit.
  int found = 0;
  for (const ClipVertex& p : o1) {
    for (const ClipVertex& q : o2) {
      found += p.position.x == 0.0 && p.position == q.position;
    }
  }
  EXPECT_EQ(found, 1);
}

TEST(Geometry, PlaneOrderDoesNotChangeTheRegion) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int trial = 0; trial < 200; ++trial) {
    const auto tri = Triangle({u(rng), u(rng), 0, 1}, {u(rng), u(rng), 0, 1},
                              {u(rng), u(rng), 0, 1});
    const std::vector<ClipPlane> planes = {
        ClipPlane(glm::dvec4(u(rng), u(rng), 0, 0), u(rng) * 0.5),
        ClipPlane(glm::dvec4(u(rng), u(rng), 0, 0), u(rng) * 0.5),
        ClipPlane(glm::dvec4(u(rng), u(rng), 0, 0), u(rng) * 0.5)};
    const std::vector<ClipPlane> reversed(planes.rbegin(), planes.rend());
    auto p1 = tri, p2 = tri;
    std::vector<ClipVertex> scratch;
    const bool k1 = ClipPolygon(p1, planes, scratch);
    const bool k2 = ClipPolygon(p2, reversed, scratch);
    const double a1 = k1 ? std::abs(Area2(p1)) : 0.0;
    const double a2 = k2 ? std::abs(Area2(p2)) : 0.0;
    EXPECT_NEAR(a1, a2, 1e-12) << "trial " << trial;
    for (const auto* p : {&p1, &p2}) {
      ExpectBaryReproducesPositions(tri, *p);
      for (const ClipVertex& v : *p) {
        for (const ClipPlane& plane : planes) EXPECT_GE(plane.Distance(v.position), -1e-12);
      }
    }
  }
}

// Strictly inside a convex polygon (either winding), by exact sign tests.
bool InsideConvex(const std::vector<ClipVertex>& p, glm::dvec2 q) {
  int pos = 0, neg = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const glm::dvec4& a = p[i].position;
    const glm::dvec4& b = p[(i + 1) % p.size()].position;
    const double e = (b.x - a.x) * (q.y - a.y) - (b.y - a.y) * (q.x - a.x);
    pos += e > 0;
    neg += e < 0;
  }
  return pos == static_cast<int>(p.size()) || neg == static_cast<int>(p.size());
}

// Distance of q to the line of a-b.
double LineDistance(glm::dvec2 a, glm::dvec2 b, glm::dvec2 q) {
  const glm::dvec2 d = b - a;
  return std::abs(d.x * (q.y - a.y) - d.y * (q.x - a.x)) / glm::length(d);
}

TEST(Geometry, ClippedRegionMatchesPointSamplingOracle) {
  // w = 1, so the clip is 2D: a point is in the result iff it is in the
  // triangle and inside every plane. Points near a boundary line are skipped.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int trial = 0; trial < 100; ++trial) {
    const auto tri = Triangle({u(rng), u(rng), 0, 1}, {u(rng), u(rng), 0, 1},
                              {u(rng), u(rng), 0, 1});
    std::vector<ClipPlane> planes;
    for (int i = 0; i < 4; ++i) {
      planes.push_back(ClipPlane(glm::dvec4(u(rng), u(rng), 0, 0), u(rng) * 0.3));
    }
    auto clipped = tri;
    std::vector<ClipVertex> scratch;
    const bool kept = ClipPolygon(clipped, planes, scratch);
    int checked = 0;
    for (int iy = 0; iy < 40; ++iy) {
      for (int ix = 0; ix < 40; ++ix) {
        const glm::dvec2 q(-1.5 + 3.0 * (ix + 0.5) / 40, -1.5 + 3.0 * (iy + 0.5) / 40);
        double margin = 1e9;
        for (int i = 0; i < 3; ++i) {
          margin = std::min(margin, LineDistance(glm::dvec2(tri[i].position),
                                                 glm::dvec2(tri[(i + 1) % 3].position), q));
        }
        bool expected = InsideConvex(tri, q);
        for (const ClipPlane& p : planes) {
          const double d = p.Distance(glm::dvec4(q, 0, 1));
          margin = std::min(margin, std::abs(d) / glm::length(glm::dvec2(p.normal)));
          expected = expected && d > 0;
        }
        if (margin < 1e-9) continue;
        ++checked;
        EXPECT_EQ(kept && InsideConvex(clipped, q), expected)
            << "trial " << trial << " point " << q.x << "," << q.y;
      }
    }
    EXPECT_GT(checked, 1500);
  }
}

TEST(Geometry, EmptyInputGivesEmptyOutput) {
  std::vector<ClipVertex> out{{glm::dvec4(1), glm::dvec3(1)}};
  ClipPolygonToPlane({}, kXPositive, out);
  EXPECT_TRUE(out.empty());
}

}  // namespace
}  // namespace tessera::geometry
