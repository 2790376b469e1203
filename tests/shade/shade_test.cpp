// Shading and resolve against independent references: ambient is the
// material colour bit for bit, flat follows analytic N·L (and, under random
// model matrices, normals from the inverse transpose and a light from
// glm::lookAt), the box filter gives k/4 alpha, false colours differ per
// mesh, and bad ids are Errors.
#include "shade/shade.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <glm/gtc/matrix_transform.hpp>
#include <random>
#include <string>
#include <vector>

namespace tessera::shade {
namespace {

const SamplePattern kFour{{{0.25, 0.25}, {0.75, 0.25}, {0.25, 0.75}, {0.75, 0.75}}};

/// One mesh whose triangles are given corner by corner, placed once per
/// colour with the identity model; camera at (0, 0, 5) looking down -z, so
/// view axes are world axes.
scene::Scene MakeScene(const std::vector<glm::dvec3>& corners,
                       const std::vector<glm::vec3>& colors) {
  scene::Scene s;
  s.camera.eye = {0, 0, 5};
  s.camera.target = {0, 0, 0};
  s.camera.up = {0, 1, 0};
  scene::Mesh mesh;
  for (const glm::dvec3& p : corners) {
    mesh.indices.push_back(static_cast<std::uint32_t>(mesh.x.size()));
    mesh.x.push_back(static_cast<float>(p.x));
    mesh.y.push_back(static_cast<float>(p.y));
    mesh.z.push_back(static_cast<float>(p.z));
  }
  s.meshes.push_back(mesh);
  for (const glm::vec3& c : colors) s.instances.push_back({0, glm::dmat4(1.0), {c, 1.0f}});
  return s;
}

/// A buffer with every sample empty.
VisibilityBuffer Empty(int width, int height, const SamplePattern& pattern) {
  VisibilityBuffer b;
  b.Reset(width, height, pattern, DepthFormat::kF32Reversed);
  return b;
}

void Cover(VisibilityBuffer& b, int x, int y, int s, std::uint32_t mesh, std::uint32_t prim) {
  b.mesh_id[b.Index(x, y, s)] = mesh;
  b.prim_id[b.Index(x, y, s)] = prim;
  b.depth[b.Index(x, y, s)] = 0.5f;
}

void CoverPixel(VisibilityBuffer& b, int x, int y, std::uint32_t mesh, std::uint32_t prim) {
  for (int s = 0; s < b.pattern.count(); ++s) Cover(b, x, y, s, mesh, prim);
}

const std::vector<glm::dvec3> kXyTriangle = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};

TEST(Shade, ShadingNamesRoundTrip) {
  for (Shading s : {Shading::kNone, Shading::kAmbient, Shading::kFlat, Shading::kGouraud,
                    Shading::kPhong}) {
    EXPECT_EQ(ParseShading(ToString(s)), s);
  }
  EXPECT_FALSE(ParseShading("toon").has_value());
  EXPECT_FALSE(ParseShading("Phong").has_value());
  EXPECT_FALSE(ParseShading("").has_value());
}

TEST(Shade, AmbientIsExactlyTheMaterialColourOnCoveredPixels) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<glm::vec3> colors;
  for (int i = 0; i < 5; ++i) colors.push_back({unit(rng), unit(rng), unit(rng)});
  const scene::Scene s = MakeScene(kXyTriangle, colors);
  for (const SamplePattern& pattern : {SamplePattern::Center(), kFour}) {
    VisibilityBuffer b = Empty(6, 2, pattern);
    for (int x = 0; x < 5; ++x) CoverPixel(b, x, 0, static_cast<std::uint32_t>(x), 0);
    const Image image = Shade(b, s, Shading::kAmbient);
    ASSERT_EQ(image.width, 6);
    ASSERT_EQ(image.height, 2);
    ASSERT_EQ(image.pixels.size(), 12u);
    for (int x = 0; x < 5; ++x) {
      EXPECT_EQ(image.at(x, 0), glm::vec4(colors[x], 1.0f)) << "pixel " << x;
    }
    for (int x = 0; x < 6; ++x) EXPECT_EQ(image.at(x, 1), glm::vec4(0.0f)) << "uncovered " << x;
    EXPECT_EQ(image.at(5, 0), glm::vec4(0.0f));
  }
}

TEST(Shade, BoxFilterGivesQuarterStepsOfAlpha) {
  const glm::vec3 color(0.9f, 0.3f, 0.7f);
  const scene::Scene s = MakeScene(kXyTriangle, {color});
  // Pixel m covers the samples of the bit set m, so every subset appears.
  VisibilityBuffer b = Empty(16, 1, kFour);
  for (int m = 0; m < 16; ++m) {
    for (int bit = 0; bit < 4; ++bit) {
      if (m & (1 << bit)) Cover(b, m, 0, bit, 0, 0);
    }
  }
  const Image image = Shade(b, s, Shading::kAmbient);
  for (int m = 0; m < 16; ++m) {
    const float coverage = std::popcount(static_cast<unsigned>(m)) / 4.0f;
    EXPECT_EQ(image.at(m, 0).a, coverage) << "mask " << m;
    for (int c = 0; c < 3; ++c) {
      EXPECT_FLOAT_EQ(image.at(m, 0)[c], color[c] * coverage) << "mask " << m;
    }
  }
}

TEST(Shade, BoxFilterAveragesTwoMeshesInOnePixel) {
  const glm::vec3 a(1.0f, 0.0f, 0.5f), c(0.0f, 0.5f, 0.25f);
  const scene::Scene s = MakeScene(kXyTriangle, {a, c});
  VisibilityBuffer b = Empty(1, 1, kFour);
  Cover(b, 0, 0, 0, 0, 0);
  Cover(b, 0, 0, 1, 1, 0);
  Cover(b, 0, 0, 2, 1, 0);
  const glm::vec4 p = Shade(b, s, Shading::kAmbient).at(0, 0);
  for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(p[k], (a[k] + 2.0f * c[k]) / 4.0f);
  EXPECT_EQ(p.a, 0.75f);
}

/// The flat result of one triangle (both windings must agree).
glm::vec4 FlatColour(const std::vector<glm::dvec3>& triangle, glm::vec3 color) {
  const scene::Scene s = MakeScene(triangle, {color});
  VisibilityBuffer b = Empty(1, 1, SamplePattern::Center());
  CoverPixel(b, 0, 0, 0, 0);
  const glm::vec4 forward = Shade(b, s, Shading::kFlat).at(0, 0);
  const scene::Scene reversed = MakeScene({triangle[0], triangle[2], triangle[1]}, {color});
  EXPECT_EQ(Shade(b, reversed, Shading::kFlat).at(0, 0), forward) << "two-sided";
  return forward;
}

void ExpectIntensity(const glm::vec4& got, glm::vec3 color, double intensity) {
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(got[k], color[k] * intensity, 1e-6) << k;
  EXPECT_EQ(got.a, 1.0f);
}

TEST(Shade, ThreeSamplesAverageByDivision) {
  // A pattern whose count is not a power of two: a fully covered pixel
  // keeps the ambient colour bit for bit, one of three gives alpha 1/3.
  const SamplePattern three{{{0.2, 0.2}, {0.8, 0.4}, {0.4, 0.8}}};
  const glm::vec3 colour(0.3f, 0.55f, 0.9f);
  const scene::Scene s = MakeScene(kXyTriangle, {colour});
  VisibilityBuffer b = Empty(2, 1, three);
  CoverPixel(b, 0, 0, 0, 0);
  Cover(b, 1, 0, 1, 0, 0);
  const Image image = Shade(b, s, Shading::kAmbient);
  EXPECT_EQ(image.pixels[0], glm::vec4(colour, 1.0f));
  EXPECT_EQ(image.pixels[1].a, static_cast<float>(1.0 / 3.0));
  EXPECT_EQ(image.pixels[1].r, static_cast<float>(static_cast<double>(colour.r) / 3.0));
}

TEST(Shade, IntoAReusedImageEqualsAFreshOne) {
  // Random ids over two meshes of 40 triangles (a quarter of the samples
  // empty), every model the viewer reuses colours for and the two it does
  // not: shading into an image that held another frame (another size,
  // other values) gives the bytes of a fresh one.
  std::mt19937 rng(77);
  std::vector<glm::dvec3> corners;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 120; ++i) corners.push_back({u(rng), u(rng), u(rng)});
  const scene::Scene s = MakeScene(corners, {{0.9f, 0.2f, 0.1f}, {0.1f, 0.7f, 0.4f}});
  for (const SamplePattern& pattern : {SamplePattern::Center(), kFour}) {
    VisibilityBuffer b = Empty(37, 23, pattern);
    for (std::size_t i = 0; i < b.mesh_id.size(); ++i) {
      if (rng() % 4 == 0) continue;
      // Runs of equal ids, as faces give, and changes inside pixels.
      const std::uint32_t prim = static_cast<std::uint32_t>((i / 5) % 40);
      b.mesh_id[i] = static_cast<std::uint32_t>((i / 7) % 2);
      b.prim_id[i] = rng() % 6 == 0 ? static_cast<std::uint32_t>(rng() % 40) : prim;
      b.depth[i] = 0.5f;
    }
    for (Shading shading : {Shading::kNone, Shading::kAmbient, Shading::kFlat}) {
      SCOPED_TRACE(std::string(ToString(shading)) + " samples " + std::to_string(pattern.count()));
      const Image fresh = Shade(b, s, {shading, {}, 2});
      Image reused;
      reused.width = 50;
      reused.height = 50;
      reused.pixels.assign(2500, glm::vec4(7.0f));
      Shade(b, s, {shading, {}, 2}, reused);
      EXPECT_EQ(reused.width, fresh.width);
      EXPECT_EQ(reused.height, fresh.height);
      ASSERT_EQ(reused.pixels.size(), fresh.pixels.size());
      EXPECT_EQ(std::memcmp(reused.pixels.data(), fresh.pixels.data(),
                            fresh.pixels.size() * sizeof(glm::vec4)),
                0);
      // And (one sample per pixel, where the float colour is the whole
      // pixel) a pixel's colour is its sample's shaded alone.
      if (pattern.count() != 1) continue;
      for (int x = 0; x < 37; ++x) {
        glm::dvec4 sum(0.0);
        for (int k = 0; k < pattern.count(); ++k) {
          const std::size_t index = b.Index(x, 11, k);
          if (b.mesh_id[index] == kNoHit) continue;
          VisibilityBuffer one = Empty(1, 1, SamplePattern::Center());
          Cover(one, 0, 0, 0, b.mesh_id[index], b.prim_id[index]);
          sum += glm::dvec4(Shade(one, s, {shading, {}, 1}).pixels[0]);
        }
        const glm::vec4 expected(sum / static_cast<double>(pattern.count()));
        EXPECT_EQ(fresh.pixels[static_cast<std::size_t>(11) * 37 + x], expected) << x;
      }
    }
  }
}

TEST(Shade, FlatFollowsLambertWithTheShoulderLight) {
  const glm::vec3 color(0.8f, 0.6f, 0.4f);
  // With view axes equal to world axes the light is (-0.4, 0.6, 1)/|·|.
  const glm::dvec3 light = glm::normalize(glm::dvec3(-0.4, 0.6, 1.0));
  const glm::dvec3 u = glm::normalize(glm::cross(light, glm::dvec3(0, 0, 1)));
  const glm::dvec3 w = glm::cross(light, u);
  // Facing the light: N = L, full diffuse, 0.15 + 0.85 = 1.
  ExpectIntensity(FlatColour({{0, 0, 0}, u, w}, color), color, 1.0);
  // Containing the light direction: N·L = 0, ambient only.
  ExpectIntensity(FlatColour({{0, 0, 0}, light, u}, color), color, 0.15);
  // In the xy-plane: N = +z, N·L = 1/sqrt(0.16 + 0.36 + 1).
  ExpectIntensity(FlatColour(kXyTriangle, color), color, 0.15 + 0.85 / std::sqrt(1.52));
  // Seen side turned away from the light: N·L < 0 clamps to ambient.
  const glm::dvec3 n = glm::normalize(glm::dvec3(0.4, -0.6, 0.2));
  const glm::dvec3 t = glm::normalize(glm::cross(n, glm::dvec3(1, 0, 0)));
  ExpectIntensity(FlatColour({{0, 0, 0}, t, glm::cross(n, t)}, color), color, 0.15);
  // A degenerate face has no normal: ambient only.
  ExpectIntensity(FlatColour({{0, 0, 0}, {1, 1, 1}, {2, 2, 2}}, color), color, 0.15);
}

glm::dmat4 RandomModel(std::mt19937& rng) {
  std::uniform_real_distribution<double> sym(-1.0, 1.0), scale(0.2, 3.0);
  glm::dvec3 axis(sym(rng), sym(rng), sym(rng));
  if (glm::length(axis) < 1e-3) axis = {0, 1, 0};
  glm::dmat4 m = glm::translate(glm::dmat4(1.0), glm::dvec3(sym(rng), sym(rng), sym(rng)));
  m = glm::rotate(m, 3.0 * sym(rng), glm::normalize(axis));
  const double mirror = sym(rng) < 0 ? -1.0 : 1.0;
  return glm::scale(m, glm::dvec3(mirror * scale(rng), scale(rng), scale(rng)));
}

TEST(Shade, FlatMatchesInverseTransposeNormalsUnderRandomModels) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> sym(-1.0, 1.0);
  constexpr int kTriangles = 24, kModels = 8;
  std::vector<glm::dvec3> corners;
  for (int i = 0; i < 3 * kTriangles; ++i) corners.push_back({sym(rng), sym(rng), sym(rng)});
  const glm::vec3 color(0.5f, 0.75f, 1.0f);
  scene::Scene s = MakeScene(corners, std::vector<glm::vec3>(kModels, color));
  s.camera.eye = {4.0, 2.5, 6.0};
  s.camera.target = {0.3, -0.2, 0.1};
  s.camera.up = {0.1, 1.0, 0.0};
  for (scene::Instance& instance : s.instances) instance.model = RandomModel(rng);
  VisibilityBuffer b = Empty(kTriangles, kModels, SamplePattern::Center());
  for (int y = 0; y < kModels; ++y) {
    for (int x = 0; x < kTriangles; ++x) CoverPixel(b, x, y, y, x);
  }
  const Image image = Shade(b, s, Shading::kFlat);
  // Oracle: normals transform by the inverse transpose; the light goes from
  // view to world by the inverse of glm::lookAt's rotation.
  const glm::dmat3 world_from_view =
      glm::inverse(glm::dmat3(glm::lookAt(s.camera.eye, s.camera.target, s.camera.up)));
  const glm::dvec3 light = glm::normalize(world_from_view * glm::dvec3(-0.4, 0.6, 1.0));
  for (int y = 0; y < kModels; ++y) {
    const glm::dmat4& model = s.instances[y].model;
    const glm::dmat3 normal_matrix = glm::transpose(glm::inverse(glm::dmat3(model)));
    for (int x = 0; x < kTriangles; ++x) {
      const glm::dvec3 p0(s.meshes[0].x[3 * x], s.meshes[0].y[3 * x], s.meshes[0].z[3 * x]);
      const glm::dvec3 p1(s.meshes[0].x[3 * x + 1], s.meshes[0].y[3 * x + 1],
                          s.meshes[0].z[3 * x + 1]);
      const glm::dvec3 p2(s.meshes[0].x[3 * x + 2], s.meshes[0].y[3 * x + 2],
                          s.meshes[0].z[3 * x + 2]);
      glm::dvec3 n = glm::normalize(normal_matrix * glm::cross(p1 - p0, p2 - p0));
      const glm::dvec3 world_p0(model * glm::dvec4(p0, 1.0));
      if (glm::dot(n, s.camera.eye - world_p0) < 0) n = -n;
      const double intensity = 0.15 + 0.85 * std::max(0.0, glm::dot(n, light));
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(image.at(x, y)[k], color[k] * intensity, 1e-5) << x << "," << y;
      }
    }
  }
}

TEST(Shade, NoneGivesEveryMeshItsOwnColour) {
  constexpr int kMeshes = 64;
  const std::vector<glm::dvec3> two = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0},
                                       {0, 0, 0}, {0, 0, 1}, {1, 0, 0}};
  const scene::Scene s = MakeScene(two, std::vector<glm::vec3>(kMeshes, glm::vec3(0.5f)));
  VisibilityBuffer b = Empty(kMeshes, 2, SamplePattern::Center());
  for (int x = 0; x < kMeshes; ++x) {
    CoverPixel(b, x, 0, static_cast<std::uint32_t>(x), 0);
    CoverPixel(b, x, 1, static_cast<std::uint32_t>(x), 1);
  }
  const Image image = Shade(b, s, Shading::kNone);
  for (int x = 0; x < kMeshes; ++x) {
    EXPECT_EQ(image.at(x, 0), image.at(x, 1)) << "one colour per mesh, not per triangle";
    EXPECT_EQ(image.at(x, 0).a, 1.0f);
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(image.at(x, 0)[k], 0.0f);
      EXPECT_LE(image.at(x, 0)[k], 1.0f);
    }
    for (int other = 0; other < x; ++other) {
      EXPECT_NE(image.at(x, 0), image.at(other, 0)) << x << " vs " << other;
    }
  }
  // The two first meshes must be told apart at a glance, not by one ulp.
  const glm::vec4 d = glm::abs(image.at(0, 0) - image.at(1, 0));
  EXPECT_GT(std::max({d.r, d.g, d.b}), 0.2f);
}

void ExpectShadeError(const VisibilityBuffer& b, const scene::Scene& s, Shading shading,
                      const std::string& what) {
  try {
    Shade(b, s, shading);
    ADD_FAILURE() << "expected an Error: " << what;
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("shade: ", 0), 0u) << e.what();
  }
}

TEST(Shade, OutOfRangeIdsAndBrokenBuffersAreErrors) {
  const scene::Scene s = MakeScene(kXyTriangle, {glm::vec3(1.0f), glm::vec3(0.5f)});
  for (Shading shading : {Shading::kNone, Shading::kAmbient, Shading::kFlat}) {
    VisibilityBuffer bad_mesh = Empty(3, 3, kFour);
    Cover(bad_mesh, 2, 1, 3, 2, 0);
    ExpectShadeError(bad_mesh, s, shading, "mesh id 2 of 2");
    VisibilityBuffer bad_prim = Empty(3, 3, kFour);
    Cover(bad_prim, 1, 2, 0, 1, 1);
    ExpectShadeError(bad_prim, s, shading, "triangle 1 of 1");
    scene::Scene bad_instance = s;
    bad_instance.instances[1].mesh = 4;
    VisibilityBuffer ok = Empty(3, 3, kFour);
    Cover(ok, 0, 0, 0, 1, 0);
    ExpectShadeError(ok, bad_instance, shading, "instance of mesh data 4");
    VisibilityBuffer truncated = ok;
    truncated.prim_id.pop_back();
    ExpectShadeError(truncated, s, shading, "truncated prim ids");
    VisibilityBuffer no_samples = ok;
    no_samples.pattern.offsets.clear();
    ExpectShadeError(no_samples, s, shading, "no samples");
  }
  scene::Scene bad_vertex = s;
  bad_vertex.meshes[0].indices[2] = 3;
  VisibilityBuffer one = Empty(1, 1, SamplePattern::Center());
  CoverPixel(one, 0, 0, 0, 0);
  ExpectShadeError(one, bad_vertex, Shading::kFlat, "vertex 3 of 3");
  scene::Scene blind = s;
  blind.camera.target = blind.camera.eye;
  ExpectShadeError(one, blind, Shading::kFlat, "camera without orientation");
}

}  // namespace
}  // namespace tessera::shade
