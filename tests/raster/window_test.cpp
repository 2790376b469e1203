// Setup's vertex window (detail/setup.h VertexWindow) and the frame's vertex
// pass (MeshVertices) against the whole-mesh vertex stage: for meshes in
// index order, shuffled index buffers (one slot per corner), shared
// vertices and triangles crossing the near plane and the guard band, every
// set-up triangle and every counter must be the same bits, and bad input
// must give the same error.
#include <algorithm>
#include <bit>
#include <cstring>
#include <functional>
#include <limits>
#include <numeric>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "raster/detail/frame.h"
#include "raster/detail/setup.h"
#include "raster/detail/simd.h"
#include "raster/detail/vertex.h"
#include "raster/test_oracle.h"

namespace tessera::raster {
namespace {

using testing::Camera90;
using testing::ErrorOf;

// A grid of (n+1)^2 shared vertices in front of the camera, some beyond the
// near plane and far outside the view (guard-band clipping at 16 bits), with
// two triangles per cell in row order; `shuffle` permutes the vertex ids so
// that a batch's index window spans the mesh.
scene::Mesh GridMesh(std::uint64_t seed, int n, bool shuffle) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  scene::Mesh m;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      const double u = (i - n / 2.0) / n, v = (j - n / 2.0) / n;
      m.x.push_back(static_cast<float>(u * 400.0 + jitter(rng)));
      m.y.push_back(static_cast<float>(v * 0.3 + 0.1 * jitter(rng)));
      m.z.push_back(static_cast<float>(-0.2 - 8.0 * (v + 0.5) + 0.1 * jitter(rng)));
    }
  }
  const auto id = [n](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      m.indices.insert(m.indices.end(), {id(i, j), id(i + 1, j), id(i, j + 1)});
      m.indices.insert(m.indices.end(), {id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  if (shuffle) {
    std::vector<std::uint32_t> perm(m.x.size());
    std::iota(perm.begin(), perm.end(), 0u);
    std::shuffle(perm.begin(), perm.end(), rng);
    for (std::uint32_t& i : m.indices) i = perm[i];
    scene::Mesh moved = m;
    for (std::size_t v = 0; v < perm.size(); ++v) {
      moved.x[perm[v]] = m.x[v];
      moved.y[perm[v]] = m.y[v];
      moved.z[perm[v]] = m.z[v];
    }
    m.x = moved.x;
    m.y = moved.y;
    m.z = moved.z;
  }
  return m;
}

bool SameBits(const void* a, const void* b, std::size_t n) { return std::memcmp(a, b, n) == 0; }

void ExpectSameTriangle(const detail::RasterTriangle& a, const detail::RasterTriangle& b) {
  for (int k = 0; k < 3; ++k) {
    const detail::Edge& ea = a.edges[k];
    const detail::Edge& eb = b.edges[k];
    EXPECT_TRUE(ea.x0 == eb.x0 && ea.y0 == eb.y0 && ea.dx == eb.dx && ea.dy == eb.dy &&
                ea.bias == eb.bias)
        << "edge " << k << " of prim " << a.prim;
    EXPECT_TRUE(SameBits(&a.bary[k], &b.bary[k], sizeof(a.bary[k]))) << "prim " << a.prim;
  }
  EXPECT_EQ(a.prim, b.prim);
  EXPECT_EQ(a.front, b.front);
  EXPECT_TRUE(a.px_min == b.px_min && a.px_max == b.px_max && a.py_min == b.py_min &&
              a.py_max == b.py_max);
  EXPECT_TRUE(SameBits(&a.depth, &b.depth, sizeof(a.depth))) << "prim " << a.prim;
  EXPECT_TRUE(SameBits(a.inv_w.data(), b.inv_w.data(), sizeof(a.inv_w))) << "prim " << a.prim;
}

struct SetupRun {
  detail::SetupBatch batch;
  bool per_corner_seen = false;
};

// Sets up `mesh` in batches of `batch_size`, with the whole-mesh vertices
// (and the vertex pass's records, if any) or (null) with the window.
SetupRun SetupAll(const detail::SetupContext& context, const scene::Mesh& mesh,
                  const glm::dmat4& mvp, const detail::ClipSpaceVertices* whole,
                  std::size_t batch_size, const detail::ScreenRecord* records = nullptr) {
  SetupRun run;
  const std::string where = "grid";
  for (std::size_t b = 0; b < mesh.num_triangles(); b += batch_size) {
    const std::size_t e = std::min(mesh.num_triangles(), b + batch_size);
    detail::SetupTriangles(context, {&mesh, whole, b, e, &where, &mvp, records}, run.batch);
    run.per_corner_seen |= !whole && run.batch.window.per_corner;
  }
  return run;
}

TEST(RasterSetup, WindowMatchesWholeMeshVertexStage) {
  for (const bool shuffle : {false, true}) {
    for (const int bits : {4, 16}) {
      scene::Scene s = testing::MakeScene(160, 90, Camera90());
      const scene::Mesh mesh = GridMesh(7 + bits, 40, shuffle);
      testing::AddInstance(s, mesh, glm::dmat4(1.0));
      RenderOptions options;
      options.subpixel_bits = bits;
      options.cull = kCullFrustum | kCullSmall;
      const detail::SetupContext context =
          detail::MakeSetupContext(s, options, SamplePattern::Center());
      const glm::dmat4 mvp = detail::ViewProjection(s, options) * s.instances[0].model;
      detail::ClipSpaceVertices whole;
      detail::TransformVertices(s.meshes[0], mvp, context.planes, whole);
      // The window transformed by the scalar code (target 0) and by the
      // SIMD kernel of every target this CPU runs.
      std::vector<std::int64_t> targets = detail::AvailableTargets();
      targets.push_back(0);
      for (const std::int64_t target : targets) {
        for (const std::size_t batch_size : {std::size_t{1}, std::size_t{97}, std::size_t{4096}}) {
          SCOPED_TRACE("target " + std::to_string(target));
          detail::SetupContext window_context = context;
          window_context.target = target;
          const SetupRun a = SetupAll(context, s.meshes[0], mvp, &whole, batch_size);
          const SetupRun b = SetupAll(window_context, s.meshes[0], mvp, nullptr, batch_size);
          ASSERT_EQ(a.batch.triangles.size(), b.batch.triangles.size());
          for (std::size_t t = 0; t < a.batch.triangles.size(); ++t) {
            ExpectSameTriangle(a.batch.triangles[t], b.batch.triangles[t]);
          }
          const detail::SetupCounts& ca = a.batch.counts;
          const detail::SetupCounts& cb = b.batch.counts;
          EXPECT_EQ(ca.frustum, cb.frustum);
          EXPECT_EQ(ca.zero_area, cb.zero_area);
          EXPECT_EQ(ca.small, cb.small);
          EXPECT_EQ(ca.rasterized, cb.rasterized);
          EXPECT_EQ(ca.clipped, cb.clipped);
          // The scene exercises clipping, culling and (shuffled) the per-corner slots.
          EXPECT_GT(ca.clipped, 0);
          EXPECT_GT(ca.frustum, 0);
          EXPECT_GT(ca.rasterized, 0);
          // A window spans ~1681 vertices shuffled: wider than 2 slots per
          // corner for 97 triangles, not for the whole mesh in one batch.
          if (batch_size == 97) {
            EXPECT_EQ(b.per_corner_seen, shuffle);
          } else if (batch_size == 4096) {
            EXPECT_FALSE(b.per_corner_seen);
          }
        }
      }
    }
  }
}

TEST(RasterSetup, WindowReportsBadVerticesLikeTheWholeMeshStage) {
  scene::Scene s = testing::MakeScene(64, 36, Camera90());
  scene::Mesh mesh = GridMesh(3, 8, false);
  testing::AddInstance(s, mesh, glm::dmat4(1.0));
  RenderOptions options;
  const detail::SetupContext context =
      detail::MakeSetupContext(s, options, SamplePattern::Center());
  const glm::dmat4 mvp = detail::ViewProjection(s, options) * s.instances[0].model;
  for (int variant = 0; variant < 3; ++variant) {
    scene::Mesh bad = mesh;
    if (variant == 0) bad.indices[3 * 50 + 1] = static_cast<std::uint32_t>(bad.x.size()) + 5;
    if (variant == 1) bad.indices[3 * 50 + 2] = std::numeric_limits<std::uint32_t>::max();
    const std::uint32_t nan_vertex = bad.indices[3 * 61];
    if (variant == 2) bad.y[nan_vertex] = std::numeric_limits<float>::quiet_NaN();
    detail::ClipSpaceVertices whole;
    detail::TransformVertices(bad, mvp, context.planes, whole);
    const std::string expected = ErrorOf([&] { SetupAll(context, bad, mvp, &whole, 4096); });
    EXPECT_NE(expected, "no error");
    const std::string what = variant == 2 ? "uses vertex " + std::to_string(nan_vertex) +
                                                " whose clip-space position is not finite"
                                          : "triangle 50 uses vertex";
    EXPECT_NE(expected.find(what), std::string::npos) << expected;
    std::vector<std::int64_t> targets = detail::AvailableTargets();
    targets.push_back(0);
    for (const std::int64_t target : targets) {
      detail::SetupContext window_context = context;
      window_context.target = target;
      EXPECT_EQ(ErrorOf([&] { SetupAll(window_context, bad, mvp, nullptr, 4096); }), expected);
      EXPECT_EQ(ErrorOf([&] { SetupAll(window_context, bad, mvp, nullptr, 7); }), expected);
    }
  }
}

// The frame's vertex pass over `mesh` in ranges of `range` vertices (the
// last one short), as the tiled engine runs it.
detail::MeshVertices VertexPass(const detail::SetupContext& context, const scene::Mesh& mesh,
                                const glm::dmat4& mvp, std::size_t range) {
  detail::MeshVertices v;
  v.Resize(mesh.num_vertices());
  for (std::size_t b = 0; b < mesh.num_vertices(); b += range) {
    detail::MeshVertexRange(context, mesh, mvp, b, std::min(mesh.num_vertices(), b + range), v);
  }
  return v;
}

void ExpectSameCompactRecords(const detail::SetupBatch& a, const detail::SetupBatch& b) {
  ASSERT_EQ(a.small.size(), b.small.size());
  for (std::size_t i = 0; i < a.small.size(); ++i) {
    EXPECT_TRUE(SameBits(&a.small[i], &b.small[i], sizeof(a.small[i]))) << "record " << i;
  }
  ASSERT_EQ(a.compact.size(), b.compact.size());
  for (std::size_t i = 0; i < a.compact.size(); ++i) {
    const detail::CompactTriangle& ca = a.compact[i];
    const detail::CompactTriangle& cb = b.compact[i];
    // Field by field: the record's tail is padding.
    EXPECT_TRUE(SameBits(ca.x, cb.x, sizeof(ca.x)) && SameBits(ca.y, cb.y, sizeof(ca.y)));
    EXPECT_TRUE(ca.prim == cb.prim && ca.full == cb.full);
    EXPECT_TRUE(SameBits(&ca.z0, &cb.z0, 4 * sizeof(float)));
    EXPECT_TRUE(ca.px_min == cb.px_min && ca.px_max == cb.px_max && ca.py_min == cb.py_min &&
                ca.py_max == cb.py_max);
  }
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  for (std::size_t t = 0; t < a.triangles.size(); ++t) {
    ExpectSameTriangle(a.triangles[t], b.triangles[t]);
  }
  const detail::SetupCounts& ca = a.counts;
  const detail::SetupCounts& cb = b.counts;
  EXPECT_TRUE(ca.frustum == cb.frustum && ca.backface == cb.backface &&
              ca.zero_area == cb.zero_area && ca.small == cb.small &&
              ca.rasterized == cb.rasterized && ca.clipped == cb.clipped);
}

// The vertex pass keeps no 1/w, so it serves compact records only: those,
// with every counter, must equal what the batches' windows give, for every
// target, in order and shuffled, with clipping and both facings.
TEST(RasterSetup, VertexPassMatchesWindow) {
  for (const bool shuffle : {false, true}) {
    for (const int bits : {4, 16}) {
      scene::Scene s = testing::MakeScene(160, 90, Camera90());
      const scene::Mesh mesh = GridMesh(11 + bits, 40, shuffle);
      testing::AddInstance(s, mesh, glm::dmat4(1.0));
      RenderOptions options;
      options.subpixel_bits = bits;
      options.cull = kCullFrustum | kCullBackface;
      detail::SetupContext context = detail::MakeSetupContext(s, options, SamplePattern::Center());
      context.compact = true;
      const glm::dmat4 mvp = detail::ViewProjection(s, options) * s.instances[0].model;
      std::vector<std::int64_t> targets = detail::AvailableTargets();
      targets.push_back(0);
      for (const std::int64_t target : targets) {
        SCOPED_TRACE("target " + std::to_string(target) + (shuffle ? " shuffled" : ""));
        context.target = target;
        // Ranges of 997 vertices: every range but the first starts
        // mid-vector on every target, and the last is short.
        const detail::MeshVertices pass = VertexPass(context, s.meshes[0], mvp, 997);
        for (const std::size_t batch_size : {std::size_t{97}, std::size_t{4096}}) {
          const SetupRun a =
              SetupAll(context, s.meshes[0], mvp, &pass.clip, batch_size, pass.records.data());
          const SetupRun b = SetupAll(context, s.meshes[0], mvp, nullptr, batch_size);
          ExpectSameCompactRecords(a.batch, b.batch);
          EXPECT_GT(a.batch.counts.clipped, 0);
          EXPECT_GT(a.batch.counts.backface, 0);
          EXPECT_GT(a.batch.small.size(), 0u);
        }
      }
    }
  }
}

TEST(RasterSetup, VertexPassReportsBadVerticesLikeTheWindow) {
  scene::Scene s = testing::MakeScene(64, 36, Camera90());
  const scene::Mesh mesh = GridMesh(5, 8, true);
  testing::AddInstance(s, mesh, glm::dmat4(1.0));
  RenderOptions options;
  detail::SetupContext context = detail::MakeSetupContext(s, options, SamplePattern::Center());
  context.compact = true;
  const glm::dmat4 mvp = detail::ViewProjection(s, options) * s.instances[0].model;
  for (int variant = 0; variant < 2; ++variant) {
    scene::Mesh bad = mesh;
    if (variant == 0) bad.indices[3 * 40 + 2] = static_cast<std::uint32_t>(bad.x.size());
    if (variant == 1) bad.z[bad.indices[3 * 45 + 1]] = std::numeric_limits<float>::infinity();
    std::vector<std::int64_t> targets = detail::AvailableTargets();
    targets.push_back(0);
    for (const std::int64_t target : targets) {
      context.target = target;
      const std::string expected = ErrorOf([&] { SetupAll(context, bad, mvp, nullptr, 4096); });
      EXPECT_NE(expected, "no error");
      const detail::MeshVertices pass = VertexPass(context, bad, mvp, 4096);
      EXPECT_EQ(
          ErrorOf([&] { SetupAll(context, bad, mvp, &pass.clip, 4096, pass.records.data()); }),
          expected);
    }
  }
}

}  // namespace
}  // namespace tessera::raster
