// Hidden-line removal: the scene's silhouette, boundary and crease edges cut
// into visible and hidden pieces against the z-buffer's snapped triangles
// (detail/hidden_line_*), and the edge image: the samples within half a
// pixel (in the minor axis) of a visible piece, written as a VisibilityBuffer.
#include <algorithm>
#include <cmath>
#include <new>
#include <string>

#include "visibility/detail/frame.h"
#include "visibility/detail/hidden_line_cut.h"
#include "visibility/detail/hidden_line_edges.h"
#include "visibility/detail/methods.h"
#include "visibility/visibility.h"

namespace tessera::visibility {

HiddenLines ComputeHiddenLines(const scene::Scene& scene, const RenderOptions& options,
                               const SamplePattern& pattern, Stats& stats) {
  const detail::Frame frame = detail::SetupFrame(scene, options, pattern, stats);
  HiddenLines lines;
  lines.width = frame.width;
  lines.height = frame.height;
  lines.depth_format = frame.format;
  lines.subpixel_bits = frame.subpixel_bits;
  detail::EdgeSet edges;
  {
    ScopedTimer timer(stats, "hidden_line.edges");
    const double aspect = static_cast<double>(scene.width) / scene.height;
    const glm::dmat4 view_projection =
        scene::ProjectionMatrix(scene.camera, aspect, options.depth) * frame.view;
    edges = detail::ExtractEdges(scene, frame.view, view_projection, options.front_face);
  }
  lines.num_edges = static_cast<std::int64_t>(edges.edges.size());
  stats.Add("hidden_line.edges", lines.num_edges);
  stats.Add("hidden_line.silhouette", edges.silhouette);
  stats.Add("hidden_line.boundary", edges.boundary);
  stats.Add("hidden_line.crease", edges.crease);
  ScopedTimer timer(stats, "hidden_line.occlusion");
  detail::TriangleGrid grid(frame);
  const detail::CutContext context{&frame, &edges, scene.camera.near, scene.camera.far};
  detail::CutScratch scratch;
  std::int64_t tests = 0;
  for (std::uint32_t e = 0; e < edges.edges.size(); ++e) {
    tests += detail::CutEdge(context, e, grid, scratch, lines.pieces);
  }
  std::int64_t visible = 0;
  for (const EdgePiece& p : lines.pieces) visible += p.visible ? 1 : 0;
  stats.Add("hidden_line.tests", tests);
  stats.Add("hidden_line.pieces.visible", visible);
  stats.Add("hidden_line.pieces.hidden", static_cast<std::int64_t>(lines.pieces.size()) - visible);
  stats.Add("hidden_line.grid_cell_px", grid.cell_px());
  return lines;
}

void ForEachPieceSample(const EdgePiece& piece, int width, int height, const SamplePattern& pattern,
                        const std::function<void(int, int, int, double)>& visit) {
  const glm::dvec2 d = piece.b - piece.a;
  if (d == glm::dvec2(0.0)) return;
  // Axis 0 is the major axis (the one the line advances along).
  const int major = std::abs(d.x) >= std::abs(d.y) ? 0 : 1;
  const int minor = 1 - major;
  const int size[2] = {width, height};
  const double lo = std::min(piece.a[major], piece.b[major]);
  const double hi = std::max(piece.a[major], piece.b[major]);
  const int first = std::max(0, static_cast<int>(std::floor(lo)) - 1);
  const int last = std::min(size[major] - 1, static_cast<int>(std::ceil(hi)));
  for (int i = first; i <= last; ++i) {
    for (int s = 0; s < pattern.count(); ++s) {
      const double pos = i + pattern.offsets[s][major];
      if (pos < lo || pos > hi) continue;
      const double t = (pos - piece.a[major]) / d[major];
      const double line = piece.a[minor] + t * d[minor];
      // The one sample row with line - 1/2 <= j + offset < line + 1/2.
      const double j = std::ceil(line - 0.5 - pattern.offsets[s][minor]);
      if (!(j >= 0.0 && j < size[minor])) continue;
      const int jj = static_cast<int>(j);
      visit(major == 0 ? i : jj, major == 0 ? jj : i, s, std::clamp(t, 0.0, 1.0));
    }
  }
}

void DrawHiddenLines(const HiddenLines& lines, const SamplePattern& pattern, VisibilityBuffer& out,
                     Stats& stats) {
  try {
    out.Reset(lines.width, lines.height, pattern, lines.depth_format);
  } catch (const std::bad_alloc&) {
    Fail("hidden-line", "cannot allocate per-sample buffers for " + std::to_string(lines.width) +
                            "x" + std::to_string(lines.height) + " pixels");
  }
  std::int64_t written = 0;
  for (const EdgePiece& p : lines.pieces) {
    if (!p.visible) continue;
    ForEachPieceSample(p, lines.width, lines.height, pattern, [&](int x, int y, int s, double t) {
      const double d = std::clamp(p.depth_a + t * (p.depth_b - p.depth_a), 0.0, 1.0);
      const float stored = StoreDepth(lines.depth_format, d);
      const std::size_t i = out.Index(x, y, s);
      if (out.mesh_id[i] != kNoHit && !DepthCloser(lines.depth_format, stored, out.depth[i])) {
        return;
      }
      // Perspective-correct: bary/w and 1/w are affine along the piece.
      const double iw = p.inv_w_a + t * (p.inv_w_b - p.inv_w_a);
      const glm::dvec3 bary =
          (p.bary_a * p.inv_w_a + t * (p.bary_b * p.inv_w_b - p.bary_a * p.inv_w_a)) / iw;
      out.depth[i] = stored;
      out.mesh_id[i] = p.mesh;
      out.prim_id[i] = p.prim;
      out.b1[i] = static_cast<float>(bary.y);
      out.b2[i] = static_cast<float>(bary.z);
      ++written;
    });
  }
  stats.Add("samples.written", written);
}

namespace detail {

void RenderHiddenLine(const scene::Scene& scene, const RenderOptions& options,
                      const SamplePattern& pattern, VisibilityBuffer& out, Stats& stats) {
  const HiddenLines lines = ComputeHiddenLines(scene, options, pattern, stats);
  ScopedTimer timer(stats, "hidden_line.draw");
  DrawHiddenLines(lines, pattern, out, stats);
}

}  // namespace detail
}  // namespace tessera::visibility
