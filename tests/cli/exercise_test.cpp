// The facts docs/exercise.md states about the lecture's cube exercise, checked
// on the visibility buffers of the scene files its figures are rendered from:
// backface culling removes exactly the faces with N·E < 0 (computed here, in
// world space); with it a convex cube needs no depth test; without either the
// back faces drawn last show; a second object or a concave one breaks culling.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "api/api.h"

namespace {

using tessera::kCullBackface;
using tessera::kCullNone;
using tessera::kNoHit;
using tessera::RenderOptions;
using tessera::VisibilityBuffer;
using tessera::scene::Scene;

const std::filesystem::path kScenes = std::filesystem::path(TESSERA_SOURCE_DIR) / "scenes";

Scene Load(const std::string& name) {
  tessera::Stats stats;
  return tessera::scene::LoadScene(kScenes / name, {}, stats);
}

tessera::api::Frame Render(const Scene& s, std::uint32_t cull, bool depth_test) {
  RenderOptions o;
  o.cull = cull;
  o.depth_test = depth_test;
  o.threads = 2;
  return tessera::api::Renderer(o).Render(s);
}

/// back[instance][triangle]: the lecture's object-space test N·E < 0, with
/// N = (b − a) × (c − a) of the world-space corners and E = eye − a. Asserts
/// that no triangle is within |cos| < 1e-2 of edge-on: docs/culling.md found
/// N·E and the snapped signed area to disagree beyond that only on triangles
/// of about a pixel, and these cover thousands (the canonical camera sees the
/// cube's top at |cos| ≈ 0.03).
std::vector<std::vector<bool>> BackFaces(const Scene& s) {
  std::vector<std::vector<bool>> back;
  for (const auto& instance : s.instances) {
    const auto& m = s.meshes[instance.mesh];
    const auto corner = [&](std::uint32_t v) {
      return glm::dvec3(instance.model * glm::dvec4(m.x[v], m.y[v], m.z[v], 1.0));
    };
    back.emplace_back();
    for (std::size_t t = 0; t < m.num_triangles(); ++t) {
      const glm::dvec3 a = corner(m.indices[3 * t]), b = corner(m.indices[3 * t + 1]),
                       c = corner(m.indices[3 * t + 2]);
      const glm::dvec3 n = glm::cross(b - a, c - a), e = s.camera.eye - a;
      const double cos = glm::dot(n, e) / (glm::length(n) * glm::length(e));
      EXPECT_GE(std::abs(cos), 1e-2) << "triangle " << t << " is nearly edge-on";
      back.back().push_back(cos < 0.0);
    }
  }
  return back;
}

std::int64_t Count(const std::vector<std::vector<bool>>& back) {
  std::int64_t n = 0;
  for (const auto& mesh : back) {
    for (const bool b : mesh) n += b;
  }
  return n;
}

bool SameSurface(const VisibilityBuffer& a, const VisibilityBuffer& b, std::size_t i) {
  return a.mesh_id[i] == b.mesh_id[i] && a.prim_id[i] == b.prim_id[i];
}

std::int64_t Differences(const VisibilityBuffer& a, const VisibilityBuffer& b) {
  std::int64_t n = 0;
  for (std::size_t i = 0; i < a.num_samples(); ++i) n += !SameSurface(a, b, i);
  return n;
}

std::int64_t Covered(const VisibilityBuffer& v) {
  std::int64_t n = 0;
  for (const std::uint32_t id : v.mesh_id) n += id != kNoHit;
  return n;
}

TEST(CliExercise, BackfaceCounterIsTheNumberOfFacesTurnedAway) {
  // The exercise's three-quarter view sees three faces of the cube (6 of 12
  // triangles turned away); the canonical camera, between the ±x planes and
  // above the top, sees two (8 of 12).
  for (const char* name : {"cube_exercise.json", "cube.json", "cube_pair.json",
                           "cube_notch.json"}) {
    SCOPED_TRACE(name);
    Scene s = Load(name);
    s.width = std::min(s.width, 480);
    s.height = std::min(s.height, 270);
    const std::int64_t back = Count(BackFaces(s));
    const auto frame = Render(s, kCullBackface, true);
    const auto& counts = frame.stats.counts;
    EXPECT_EQ(counts.at("triangles.culled.backface"), back);
    EXPECT_EQ(counts.at("triangles.rasterized"), counts.at("triangles.input") - back);
  }
  EXPECT_EQ(Count(BackFaces(Load("cube_exercise.json"))), 6);
  EXPECT_EQ(Count(BackFaces(Load("cube.json"))), 8);
}

TEST(CliExercise, ConvexCubeNeedsNoDepthTestWithBackfaceCulling) {
  const Scene cube = Load("cube_exercise.json");
  const VisibilityBuffer with = Render(cube, kCullBackface, true).visibility;
  const VisibilityBuffer without = Render(cube, kCullBackface, false).visibility;
  ASSERT_GT(Covered(with), with.num_samples() / 20);
  // Bit for bit: ids and depth (the z-buffer stores nothing else).
  EXPECT_EQ(without.mesh_id, with.mesh_id);
  EXPECT_EQ(without.prim_id, with.prim_id);
  EXPECT_EQ(without.depth, with.depth);
  // Culling on a closed mesh never changes the depth-tested buffer.
  EXPECT_EQ(Render(cube, kCullNone, true).visibility.prim_id, with.prim_id);
}

TEST(CliExercise, WithoutEitherTheBackFacesDrawnLastShow) {
  const Scene cube = Load("cube_exercise.json");
  const auto back = BackFaces(cube)[0];
  const VisibilityBuffer reference = Render(cube, kCullNone, true).visibility;
  const VisibilityBuffer neither = Render(cube, kCullNone, false).visibility;
  EXPECT_EQ(Covered(neither), Covered(reference));
  // Every sample of a convex cube's silhouette is covered by exactly one front
  // face, so the last triangle drawn there differs from the visible one
  // exactly when it is a back face; and it was drawn after the front face.
  std::int64_t wrong = 0;
  for (std::size_t i = 0; i < neither.num_samples(); ++i) {
    if (neither.mesh_id[i] == kNoHit) continue;
    const bool differs = !SameSurface(neither, reference, i);
    ASSERT_EQ(differs, static_cast<bool>(back[neither.prim_id[i]])) << "sample " << i;
    if (differs) {
      EXPECT_GT(neither.prim_id[i], reference.prim_id[i]) << "sample " << i;
    }
    wrong += differs;
  }
  // A sizeable part of the picture, not a few edge samples.
  EXPECT_GT(wrong, Covered(reference) / 10);
}

TEST(CliExercise, SecondObjectBreaksBackfaceCullingAlone) {
  const Scene pair = Load("cube_pair.json");
  ASSERT_EQ(pair.instances.size(), 2u);
  const VisibilityBuffer reference = Render(pair, kCullBackface, true).visibility;
  const VisibilityBuffer culled = Render(pair, kCullBackface, false).visibility;
  // Where the far cube (instance 1, drawn second) covers a sample on its own,
  // it is what the culled, depth-test-free buffer shows; elsewhere that buffer
  // is right.
  Scene far_only = pair;
  far_only.instances.erase(far_only.instances.begin());
  const VisibilityBuffer far = Render(far_only, kCullBackface, true).visibility;
  std::int64_t far_over_near = 0;
  for (std::size_t i = 0; i < culled.num_samples(); ++i) {
    if (far.mesh_id[i] != kNoHit) {
      ASSERT_EQ(culled.mesh_id[i], 1u) << "sample " << i;
      ASSERT_EQ(culled.prim_id[i], far.prim_id[i]) << "sample " << i;
      far_over_near += reference.mesh_id[i] == 0;
    } else {
      ASSERT_TRUE(SameSurface(culled, reference, i)) << "sample " << i;
    }
  }
  EXPECT_EQ(Differences(reference, culled), far_over_near);
  EXPECT_GT(far_over_near, Covered(reference) / 20);
}

TEST(CliExercise, ConcaveObjectBreaksBackfaceCullingAlone) {
  const Scene notch = Load("cube_notch.json");
  const auto back = BackFaces(notch)[0];
  const VisibilityBuffer reference = Render(notch, kCullBackface, true).visibility;
  const VisibilityBuffer culled = Render(notch, kCullBackface, false).visibility;
  EXPECT_EQ(Render(notch, kCullNone, true).visibility.prim_id, reference.prim_id);
  // Two front faces of the one object cover these samples (the near wall's
  // top and the slot behind it): the farther one, drawn later, shows.
  std::int64_t wrong = 0;
  for (std::size_t i = 0; i < culled.num_samples(); ++i) {
    if (SameSurface(culled, reference, i)) continue;
    ASSERT_NE(culled.prim_id[i], kNoHit);
    EXPECT_FALSE(back[culled.prim_id[i]]) << "sample " << i;
    EXPECT_GT(culled.prim_id[i], reference.prim_id[i]) << "sample " << i;
    EXPECT_TRUE(tessera::DepthCloser(reference.depth_format, reference.depth[i],
                                     culled.depth[i]))
        << "sample " << i;
    ++wrong;
  }
  EXPECT_GT(wrong, Covered(reference) / 20);
}

TEST(CliExercise, NotchMeshIsClosedAndOutward) {
  // Backface culling is only safe on a closed mesh with outward faces; the
  // argument of docs/exercise.md needs that of the concave example too.
  const Scene notch = Load("cube_notch.json");
  const auto& m = notch.meshes[0];
  std::vector<std::int64_t> edges(m.num_vertices() * m.num_vertices(), 0);
  double volume6 = 0.0;
  for (std::size_t t = 0; t < m.num_triangles(); ++t) {
    const std::uint32_t* v = &m.indices[3 * t];
    for (int k = 0; k < 3; ++k) {
      ++edges[v[k] * m.num_vertices() + v[(k + 1) % 3]];
      --edges[v[(k + 1) % 3] * m.num_vertices() + v[k]];
    }
    const glm::dvec3 a(m.x[v[0]], m.y[v[0]], m.z[v[0]]), b(m.x[v[1]], m.y[v[1]], m.z[v[1]]),
        c(m.x[v[2]], m.y[v[2]], m.z[v[2]]);
    volume6 += glm::dot(a, glm::cross(b, c));
  }
  // Each directed edge is matched by its reverse; the divergence theorem
  // gives the volume of the cube minus the slot, 1 − 0.4·0.6.
  for (const std::int64_t e : edges) ASSERT_EQ(e, 0);
  EXPECT_NEAR(volume6 / 6.0, 0.76, 1e-6);
}

}  // namespace
