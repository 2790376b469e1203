// The occlusion side of hidden-line removal: a drawn edge is clipped to the
// view volume, projected and snapped like a z-buffer vertex, and cut against
// every snapped triangle of the frame that reaches it on screen (found in a
// uniform grid). Each such triangle hides the parameter interval where the
// segment is inside its three edge half-planes and the triangle's depth plane
// is nearer than the edge; the union of these intervals is hidden.
#pragma once

#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "visibility/detail/frame.h"
#include "visibility/detail/hidden_line_edges.h"
#include "visibility/visibility.h"

namespace tessera::visibility::detail {

/// The frame's screen triangles binned by pixel box into square cells.
class TriangleGrid {
 public:
  explicit TriangleGrid(const Frame& frame);
  /// Screen triangles whose cells the segment a-b (pixels) passes, each once,
  /// in increasing index order.
  void Candidates(glm::dvec2 a, glm::dvec2 b, std::vector<std::uint32_t>& out);
  int cell_px() const { return cell_px_; }

 private:
  int cell_px_ = 16, cols_ = 1, rows_ = 1;
  std::vector<std::uint32_t> first_, items_, stamp_;
  std::uint32_t stamp_id_ = 0;
};

/// What cutting needs besides the frame.
struct CutContext {
  const Frame* frame = nullptr;
  const EdgeSet* edges = nullptr;
  double near = 0.1, far = 100.0;
};

/// Per-call scratch, reused across edges.
struct CutScratch {
  std::vector<std::uint32_t> candidates;
  struct Interval {
    double lo = 0.0, hi = 0.0;
    std::uint32_t triangle = 0;
  };
  std::vector<Interval> intervals;
  std::vector<std::pair<double, std::int64_t>> events;
};

/// Appends the pieces of edge `e` (none when it is outside the view or seen
/// end-on); returns the number of triangle tests made.
std::int64_t CutEdge(const CutContext& context, std::uint32_t e, TriangleGrid& grid,
                     CutScratch& scratch, std::vector<EdgePiece>& out);

}  // namespace tessera::visibility::detail
