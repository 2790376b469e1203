// Edge extraction: weld, sort the three edges of every face by their welded
// end points, and classify each group of faces sharing an edge. Everything
// is sorted on integer keys, so the edge order is deterministic.
#include "visibility/detail/hidden_line_edges.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <tuple>

namespace tessera::visibility::detail {

namespace {

// Welded id of every vertex: the smallest index with exactly the same
// position, so meshes written with per-face vertices (for normals or
// texture seams) still share their edges.
std::vector<std::uint32_t> Weld(const scene::Mesh& mesh) {
  const std::size_t n = mesh.num_vertices();
  std::vector<std::uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = static_cast<std::uint32_t>(i);
  const auto key = [&](std::uint32_t i) { return std::tuple(mesh.x[i], mesh.y[i], mesh.z[i]); };
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return key(a) < key(b) || (key(a) == key(b) && a < b);
  });
  std::vector<std::uint32_t> weld(n);
  for (std::size_t k = 0; k < n; ++k) {
    const bool same = k > 0 && key(order[k]) == key(order[k - 1]);
    weld[order[k]] = same ? weld[order[k - 1]] : order[k];
  }
  return weld;
}

// One face's side of an edge: sorted by (lo, hi, face).
struct HalfEdge {
  std::uint32_t lo = 0, hi = 0, face = 0;
  std::uint8_t slot_lo = 0, slot_hi = 0;
  bool operator<(const HalfEdge& o) const {
    return std::tie(lo, hi, face) < std::tie(o.lo, o.hi, o.face);
  }
};

struct FaceInfo {
  glm::dvec3 normal{0.0};  // view space, unnormalized; zero for a degenerate face
  bool front = false;
};

struct InstanceData {
  std::uint32_t mesh_id = 0;
  const scene::Mesh* mesh = nullptr;
  glm::dmat4 mvp{1.0};
  std::vector<FaceInfo> faces;
};

// Classifies one group of faces sharing an edge and appends it when drawn.
void AddGroup(const InstanceData& inst, const std::vector<HalfEdge>& group, EdgeSet& out) {
  const double cos_crease = std::cos(kCreaseDegrees * std::numbers::pi / 180.0);
  EdgeKind kind = EdgeKind::kBoundary;
  if (group.size() == 2) {
    const FaceInfo& f0 = inst.faces[group[0].face];
    const FaceInfo& f1 = inst.faces[group[1].face];
    if (f0.front != f1.front) {
      kind = EdgeKind::kSilhouette;
    } else {
      const double c =
          glm::dot(f0.normal, f1.normal) / (glm::length(f0.normal) * glm::length(f1.normal));
      if (!(c < cos_crease)) return;  // smooth or flat: not drawn
      kind = EdgeKind::kCrease;
    }
  }
  std::size_t drawn = 0;
  for (std::size_t k = 0; k < group.size(); ++k) {
    if (inst.faces[group[k].face].front) {
      drawn = k;
      break;
    }
  }
  const HalfEdge& h = group[drawn];
  const scene::Mesh& m = *inst.mesh;
  const auto clip = [&](std::uint32_t face, int slot) {
    const std::uint32_t v = m.indices[3 * static_cast<std::size_t>(face) + slot];
    return TransformPoint(inst.mvp, m.x[v], m.y[v], m.z[v]);
  };
  DrawnEdge e;
  e.clip_p = clip(h.face, h.slot_lo);
  e.clip_q = clip(h.face, h.slot_hi);
  e.mesh = inst.mesh_id;
  e.prim = h.face;
  e.other_prim = group.size() == 2 ? group[1 - drawn].face : kNoHit;
  e.slot_p = h.slot_lo;
  e.slot_q = h.slot_hi;
  e.kind = kind;
  e.first_face = static_cast<std::uint32_t>(out.faces.size());
  e.num_faces = static_cast<std::uint32_t>(group.size());
  for (const HalfEdge& g : group) out.faces.push_back(g.face);
  out.edges.push_back(e);
  (kind == EdgeKind::kSilhouette ? out.silhouette
   : kind == EdgeKind::kCrease   ? out.crease
                                 : out.boundary)++;
}

// Face normals and facing in view space: a face is front when its normal
// points towards the eye (the origin), i.e. n · v0 < 0 for counter-clockwise
// fronts; a face seen edge-on (n · v0 = 0) is not front.
void Faces(InstanceData& inst, const glm::dmat4& model_view, FrontFace front_face,
           const std::vector<std::uint32_t>& weld, std::vector<HalfEdge>& half) {
  const scene::Mesh& m = *inst.mesh;
  inst.faces.assign(m.num_triangles(), FaceInfo{});
  for (std::size_t t = 0; t < m.num_triangles(); ++t) {
    std::array<std::uint32_t, 3> v{}, w{};
    std::array<glm::dvec3, 3> p;
    for (int k = 0; k < 3; ++k) {
      v[k] = m.indices[3 * t + k];
      w[k] = weld[v[k]];
      p[k] = glm::dvec3(TransformPoint(model_view, m.x[v[k]], m.y[v[k]], m.z[v[k]]));
    }
    if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2]) continue;
    const glm::dvec3 n = glm::cross(p[1] - p[0], p[2] - p[0]);
    if (n == glm::dvec3(0.0)) continue;
    const double s = glm::dot(n, p[0]);
    inst.faces[t].normal = n;
    inst.faces[t].front = front_face == FrontFace::kCcw ? s < 0.0 : s > 0.0;
    for (int k = 0; k < 3; ++k) {
      const int a = k, b = (k + 1) % 3;
      const bool swap = w[b] < w[a];
      half.push_back({swap ? w[b] : w[a], swap ? w[a] : w[b], static_cast<std::uint32_t>(t),
                      static_cast<std::uint8_t>(swap ? b : a),
                      static_cast<std::uint8_t>(swap ? a : b)});
    }
  }
}

}  // namespace

EdgeSet ExtractEdges(const scene::Scene& scene, const glm::dmat4& view,
                     const glm::dmat4& view_projection, FrontFace front_face) {
  EdgeSet out;
  std::vector<HalfEdge> half, group;
  for (std::size_t i = 0; i < scene.instances.size(); ++i) {
    const scene::Instance& instance = scene.instances[i];
    InstanceData inst;
    inst.mesh_id = static_cast<std::uint32_t>(i);
    inst.mesh = &scene.meshes[instance.mesh];
    inst.mvp = view_projection * instance.model;
    half.clear();
    Faces(inst, view * instance.model, front_face, Weld(*inst.mesh), half);
    std::sort(half.begin(), half.end());
    for (std::size_t k = 0; k < half.size();) {
      std::size_t end = k + 1;
      while (end < half.size() && half[end].lo == half[k].lo && half[end].hi == half[k].hi) ++end;
      group.assign(half.begin() + static_cast<std::ptrdiff_t>(k),
                   half.begin() + static_cast<std::ptrdiff_t>(end));
      AddGroup(inst, group, out);
      k = end;
    }
  }
  return out;
}

}  // namespace tessera::visibility::detail
