// The A-buffer's per-pixel fragment list (detail/abuffer.h): sorted
// insertion, merging of one surface's fragments, culling behind a full
// opaque fragment and the bounded pool's overflow merge (Carpenter 1984,
// "The A-buffer, an antialiased hidden surface method", section 3).
#include <algorithm>
#include <bit>
#include <cstdint>

#include "raster/detail/abuffer.h"

namespace tessera::raster::detail {

namespace {

bool SameSurface(const Fragment& a, const Fragment& b) {
  return a.mesh_id == b.mesh_id && a.prim_id == b.prim_id;
}

// The lowest sample index in a non-empty mask.
int LowestSample(std::uint64_t mask) { return std::countr_zero(mask); }

// Places slots[i] at its sorted position among the otherwise sorted list.
void Resort(DepthFormat format, PixelList& list, int i) {
  Fragment* s = list.slots;
  while (i > 0 && FragmentBefore(format, s[i], s[i - 1])) {
    std::swap(s[i], s[i - 1]);
    --i;
  }
  while (i + 1 < list.count && FragmentBefore(format, s[i + 1], s[i])) {
    std::swap(s[i], s[i + 1]);
    ++i;
  }
}

// Lists longer than this are checked for repeated surfaces by replaying
// them (InsertFragment), not by comparing keys.
constexpr int kMaxSettleKeys = 64;

// The farther of two stored depths.
float Farther(DepthFormat format, float a, float b) { return Closer(format, a, b) ? b : a; }

}  // namespace

bool FragmentBefore(DepthFormat format, const Fragment& a, const Fragment& b) {
  if (Closer(format, a.depth, b.depth)) return true;
  if (Closer(format, b.depth, a.depth)) return false;
  if (a.mesh_id != b.mesh_id) return a.mesh_id < b.mesh_id;
  return a.prim_id < b.prim_id;
}

void MergeFragment(DepthFormat format, Fragment& a, const Fragment& b) {
  const bool same = SameSurface(a, b);
  const bool b_nearer = FragmentBefore(format, b, a);
  const bool b_lowest = LowestSample(b.coverage) < LowestSample(a.coverage);
  Fragment out = a;
  out.coverage = a.coverage | b.coverage;
  out.depth = b_nearer ? b.depth : a.depth;
  out.depth_far = Farther(format, a.depth_far, b.depth_far);
  if (same) {
    // One surface: the barycentrics stay those of its lowest covered sample.
    if (b_lowest) {
      out.b1 = b.b1;
      out.b2 = b.b2;
    }
  } else {
    // Two surfaces become one, seen as the nearer; both attenuate what lies
    // behind, so their opacities combine as two layers would.
    const Fragment& front = b_nearer ? b : a;
    out.mesh_id = front.mesh_id;
    out.prim_id = front.prim_id;
    out.b1 = front.b1;
    out.b2 = front.b2;
    out.alpha = 1.0f - (1.0f - a.alpha) * (1.0f - b.alpha);
  }
  out.merged = same ? (a.merged | b.merged) : 1;
  a = out;
}

void InsertFragment(DepthFormat format, int budget, std::uint64_t full_mask, const Fragment& f,
                    PixelList& list, ListCounts& counts) {
  Fragment* s = list.slots;
  for (int i = 0; i < list.count; ++i) {
    if (!SameSurface(s[i], f)) continue;
    ++counts.insertions;
    MergeFragment(format, s[i], f);
    Resort(format, list, i);
    return;
  }
  InsertNewSurface(format, budget, full_mask, f, list, counts);
}

void InsertNewSurface(DepthFormat format, int budget, std::uint64_t full_mask, const Fragment& f,
                      PixelList& list, ListCounts& counts) {
  ++counts.insertions;
  Fragment* s = list.slots;
  s[list.count] = f;
  ++list.count;
  Resort(format, list, list.count - 1);
  if (f.alpha >= 1.0f && f.coverage == full_mask) {
    // Everything that starts behind the opaque fragment's farthest sample is
    // hidden at every sample of the pixel.
    int kept = list.count;
    while (kept > 0 && Closer(format, f.depth_far, s[kept - 1].depth)) --kept;
    counts.culled += list.count - kept;
    list.count = kept;
  }
  if (list.count > budget) {
    MergeFragment(format, s[list.count - 2], s[list.count - 1]);
    --list.count;
    Resort(format, list, list.count - 1);
    ++counts.merged;
    list.approximated = true;
  }
}

void SettleList(DepthFormat format, int budget, std::uint64_t full_mask, PixelList& list,
                Fragment* replay, bool distinct_surfaces) {
  list.arrival_order = false;
  Fragment* s = list.slots;
  const int n = list.count;
  // One fragment is its own sorted list (and inserting it alone changes
  // nothing, whatever its depth).
  if (n < 2) return;
  // Distinct surfaces and no NaN depth. Unless the caller knows the
  // surfaces distinct, the surfaces as one key each, every pair compared
  // without a branch (lists are short: glass holds ~6).
  bool plain = true;
  for (int i = 0; i < n; ++i) plain &= s[i].depth == s[i].depth;
  if (plain && !distinct_surfaces) {
    std::uint64_t keys[kMaxSettleKeys];
    plain = n <= kMaxSettleKeys;
    for (int i = 0; i < n && plain; ++i) {
      keys[i] = (std::uint64_t{s[i].mesh_id} << 32) | s[i].prim_id;
    }
    for (int i = 1; i < n && plain; ++i) {
      bool repeated = false;
      for (int j = 0; j < i; ++j) repeated |= keys[i] == keys[j];
      plain = !repeated;
    }
  }
  if (plain) {
    // Insertion sort: what InsertFragment's Resort does for each arrival.
    for (int i = 1; i < n; ++i) {
      const Fragment f = s[i];
      int j = i;
      for (; j > 0 && FragmentBefore(format, f, s[j - 1]); --j) s[j] = s[j - 1];
      s[j] = f;
    }
    return;
  }
  std::copy(s, s + n, replay);
  list.count = 0;
  // Transparent fragments, at most the budget of them: nothing is culled or
  // merged by overflow, so the counts have nothing to add.
  ListCounts unused;
  for (int i = 0; i < n; ++i) InsertFragment(format, budget, full_mask, replay[i], list, unused);
}

void AppendFragment(DepthFormat format, int budget, std::uint64_t full_mask, const Fragment& f,
                    PixelList& list, ListCounts& counts, Fragment* replay) {
  if (list.arrival_order && list.count < budget) {
    ++counts.insertions;
    list.slots[list.count++] = f;
    return;
  }
  if (list.arrival_order) SettleList(format, budget, full_mask, list, replay, false);
  InsertFragment(format, budget, full_mask, f, list, counts);
}

}  // namespace tessera::raster::detail
