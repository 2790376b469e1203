// visibility: the lecture's object-space visibility methods (painter's
// algorithm, BSP tree, Warnock area subdivision, hidden-line removal). Each
// writes the same VisibilityBuffer as the z-buffer so that compare/ can check
// it against the z-buffer and Embree truth.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "core/core.h"
#include "scene/scene.h"

namespace tessera::visibility {

/// Renders `scene` with options.method (painter, bsp, warnock or hidden-line)
/// into `out` (reset to the scene's size, `pattern` and options.depth).
/// Throws Error for any other method or input the method cannot handle.
void Render(const scene::Scene& scene, const RenderOptions& options,
            const SamplePattern& pattern, VisibilityBuffer& out, Stats& stats);

// ---------------------------------------------------------------------------
// Hidden-line removal (docs/visibility.md): the edges of each mesh that a
// line drawing shows, cut into visible and hidden pieces.
// ---------------------------------------------------------------------------

/// Why an edge is drawn: between a front and a back face, with one face (or
/// more than two), or between faces of one facing bent by more than
/// kCreaseDegrees.
enum class EdgeKind : std::uint8_t { kSilhouette, kBoundary, kCrease };

/// Dihedral angle between the normals of two faces above which their edge is a crease.
inline constexpr double kCreaseDegrees = 30.0;

/// One piece of an edge on screen, visible or hidden as a whole. Depth and
/// 1/w are affine along a projected segment, so values at the ends define
/// every point (parameter t in [0, 1] from a to b).
struct EdgePiece {
  glm::dvec2 a{0.0}, b{0.0};       ///< screen positions, pixels
  double depth_a = 0.0, depth_b = 0.0;  ///< unquantized window depth at a and b
  double inv_w_a = 0.0, inv_w_b = 0.0;  ///< 1/w at a and b (perspective-correct weights)
  glm::dvec3 bary_a{0.0}, bary_b{0.0};  ///< barycentrics in the face `prim` at a and b
  std::uint32_t mesh = kNoHit;     ///< instance (the mesh id of the VisibilityBuffer)
  std::uint32_t prim = kNoHit;     ///< the face the edge is drawn with (a front face if any)
  std::uint32_t other_prim = kNoHit;  ///< the second face of a two-face edge
  std::uint32_t occluder_mesh = kNoHit, occluder_prim = kNoHit;  ///< hidden: what hides it
  std::uint32_t edge = 0;          ///< index of the edge the piece belongs to
  EdgeKind kind = EdgeKind::kBoundary;
  bool visible = true;
};

/// The pieces of every drawn edge, edge by edge (instances in order, edges
/// by their welded vertex ids), each edge's pieces in order along it.
struct HiddenLines {
  int width = 0, height = 0;
  DepthFormat depth_format = DepthFormat::kF32Reversed;
  int subpixel_bits = 8;
  std::int64_t num_edges = 0;
  std::vector<EdgePiece> pieces;
};

/// Extracts the scene's edges and cuts each against every triangle that may
/// occlude it (screen-space segment clipping with a depth comparison on the
/// z-buffer's snapped triangles). Validates like Render. Stats: counts
/// hidden_line.{edges,silhouette,boundary,crease,pieces.visible,
/// pieces.hidden,tests}, timings hidden_line.{edges,occlusion}.
HiddenLines ComputeHiddenLines(const scene::Scene& scene, const RenderOptions& options,
                               const SamplePattern& pattern, Stats& stats);

/// The samples a piece covers in a width × height image with `pattern`: for
/// an x-major piece (|dx| >= |dy|), each sample column x_s within the
/// piece's closed x range covers the one sample with y_line - 1/2 <= y_s <
/// y_line + 1/2 (y-major: the same with x and y swapped), a 1-pixel-wide
/// line per sample pattern column. `visit(x, y, s, t)` gets the pixel, the
/// sample and the parameter t in [0, 1] of the line point nearest in that
/// axis. Zero-length pieces cover nothing.
void ForEachPieceSample(const EdgePiece& piece, int width, int height,
                        const SamplePattern& pattern,
                        const std::function<void(int, int, int, double)>& visit);

/// The edge image (what Render writes for hidden-line): `out` reset to the
/// lines' size, `pattern` and depth format; every sample a visible piece
/// covers (ForEachPieceSample) gets the piece's mesh and face, the edge's
/// window depth and the barycentrics of the edge point in that face; where
/// pieces overlap the nearest wins, ties keep the earlier piece. Counts
/// samples.written.
void DrawHiddenLines(const HiddenLines& lines, const SamplePattern& pattern,
                     VisibilityBuffer& out, Stats& stats);

}  // namespace tessera::visibility
