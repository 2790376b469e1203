// The A-buffer's frame (raster.h RasterizeABuffer): the shared validation,
// a parallel vertex stage, setup and binning of every triangle chunk (kept
// for the whole frame, since a tile needs all its opaque triangles before
// its transparent ones), then per band of tile rows one task per tile into
// tile-resident fragment pools (abuffer_tile.cpp) and the band's lists
// appended to the frame's in pixel order.
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <time.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <functional>
#include <string>
#include <vector>

#include "raster/detail/abuffer_tile.h"
#include "raster/detail/bin.h"
#include "raster/detail/clusters.h"
#include "raster/detail/frame.h"
#include "raster/detail/simd.h"
#include "raster/raster.h"

namespace tessera::raster {

namespace {

using namespace detail;  // NOLINT: this file composes the detail stages

// Triangles per setup task and bin list. Larger than the tiled engine's
// 4096: every set-up triangle is kept for the whole frame, so each chunk's
// array is fresh memory, and a chunk of ~300 B × 32768 ≈ 10 MB spans whole
// 2 MiB pages that can be backed by huge pages (AdviseHugePages). A frame of
// 1M triangles still has ~30 chunks for the setup tasks.
constexpr std::size_t kChunkTriangles = 32768;

// Reserves `n` elements of fresh memory, advised for huge pages.
template <typename T>
void ReserveHuge(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
  AdviseHugePages(v.data(), v.capacity() * sizeof(T));
}

struct Chunk {
  std::uint32_t instance = 0;
  std::size_t begin = 0, end = 0;
  SetupBatch batch;
  ChunkBins bins;
  std::exception_ptr error;
};

struct ABufferFrame {
  const scene::Scene* scene = nullptr;
  const RenderOptions* options = nullptr;
  SetupContext setup;
  SampleContext sample;
  TileGrid grid;
  std::vector<std::string> where;
  std::vector<const scene::Mesh*> meshes;
  std::vector<float> alpha;  // per instance
  std::vector<Chunk> chunks;
};

void Validate(const scene::Scene& scene, const RenderOptions& options, const SamplePattern& pattern,
              const ABufferTargets& targets) {
  const std::string where = SceneWhere(scene);
  if (targets.fragments == nullptr) Fail(where, "the A-buffer needs a fragment buffer to fill");
  if (pattern.count() > kMaxFragmentSamples) {
    Fail(where, "the A-buffer's coverage masks hold at most 64 samples, not " +
                    std::to_string(pattern.count()));
  }
  if (options.abuffer_budget < 1 || options.abuffer_budget > 1024) {
    Fail(where, "abuffer_budget is " + std::to_string(options.abuffer_budget) +
                    "; use 1..1024 fragments per pixel");
  }
  if (!options.depth_test) Fail(where, "--no-depth-test does not apply to the A-buffer");
  if (options.tile_px < kBlockPx || options.tile_px > 1024 || options.tile_px % kBlockPx != 0) {
    Fail(where, "tile size is " + std::to_string(options.tile_px) +
                    " px; use a multiple of 8 from 8 to 1024");
  }
  if (options.threads < 0) Fail(where, "threads is negative; use 0 (all) or a positive count");
}

void PlanChunks(ABufferFrame& f, Stats& stats) {
  const scene::Scene& scene = *f.scene;
  for (std::size_t i = 0; i < scene.instances.size(); ++i) {
    f.where.push_back(SceneWhere(scene) + ": instance " + std::to_string(i));
    f.meshes.push_back(&InstanceMesh(scene, i, f.where.back()));
    const float opacity = scene.instances[i].material.opacity;
    if (!(opacity >= 0.0f && opacity <= 1.0f)) {
      Fail(f.where.back(), "material opacity " + std::to_string(opacity) + " is not in [0, 1]");
    }
    f.alpha.push_back(opacity);
    const ClusterCull clusters = CullClusters(scene, i, *f.meshes.back(), *f.options);
    AddClusterCounts(clusters, stats);
    for (const TriangleRange& range : clusters.kept) {
      for (std::size_t b = range.begin; b < range.end; b += kChunkTriangles) {
        Chunk& c = f.chunks.emplace_back();
        c.instance = static_cast<std::uint32_t>(i);
        c.begin = b;
        c.end = std::min(range.end, b + kChunkTriangles);
      }
    }
  }
}

void SetupAndBin(ABufferFrame& f, Stats& stats) {
  const glm::dmat4 view_projection = ViewProjection(*f.scene, *f.options);
  std::vector<ClipSpaceVertices> vertices(f.meshes.size());
  {
    ScopedTimer timer(stats, "raster.vertex");
    for (std::size_t i = 0; i < f.meshes.size(); ++i) {
      const glm::dmat4 mvp = view_projection * f.scene->instances[i].model;
      ResizeClipSpaceVertices(f.meshes[i]->num_vertices(), vertices[i]);
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, f.meshes[i]->num_vertices(), 16384),
                        [&](const tbb::blocked_range<std::size_t>& r) {
                          TransformVertexRange(f.setup.target, *f.meshes[i], mvp, f.setup.planes,
                                               r.begin(), r.end(), vertices[i]);
                        });
    }
  }
  {
    ScopedTimer timer(stats, "raster.setup");
    tbb::parallel_for(std::size_t{0}, f.chunks.size(), [&](std::size_t k) {
      Chunk& c = f.chunks[k];
      try {
        const SetupSource source{f.meshes[c.instance], &vertices[c.instance], c.begin, c.end,
                                 &f.where[c.instance]};
        // One piece per triangle is the common case; clipped triangles that
        // split into more grow the array once.
        ReserveHuge(c.batch.triangles, c.end - c.begin);
        SetupTriangles(f.setup, source, c.batch);
      } catch (...) {
        c.error = std::current_exception();
      }
    });
  }
  for (const Chunk& c : f.chunks) {  // the first error in submission order
    if (c.error) std::rethrow_exception(c.error);
  }
  ScopedTimer timer(stats, "raster.bin");
  tbb::parallel_for(std::size_t{0}, f.chunks.size(), [&](std::size_t k) {
    BinTriangles(f.grid, f.chunks[k].batch.triangles, f.chunks[k].bins);
  });
}

// Per thread: the tile scratch and the arena its tile results live in,
// kept until the lists are gathered.
using ThreadScratch = tbb::enumerable_thread_specific<ABufferScratch>;

// The tiles' counts, summed in tile order, and the largest working set.
struct FrameListCounts : ListCounts {
  std::size_t pool_bytes = 0;
};

// CPU time of the calling thread in ns: the tile stage's cost without the
// time other processes of a shared machine take from it (wall time divided
// by threads counts that too).
std::int64_t ThreadCpuNs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return std::int64_t{t.tv_sec} * 1'000'000'000 + t.tv_nsec;
}

// At most as many fragments as the frame can hold: per tile, the pixels its
// triangles' boxes cover, counted with multiplicity (a triangle adds at most
// one fragment to a pixel of its box), and never more than the budget per
// pixel. Reserved up front, the frame's array takes each band's lists as
// the band finishes and is never moved; pages past the lists' end are
// address space only, never touched.
std::size_t FragmentBound(const ABufferFrame& f, const ABufferContext& context) {
  const TileGrid& g = f.grid;
  std::vector<std::size_t> bound(static_cast<std::size_t>(g.num_tiles()), 0);
  tbb::parallel_for(0, g.num_tiles(), [&](int tile) {
    const int x0 = (tile % g.tiles_x) * g.tile_px, y0 = (tile / g.tiles_x) * g.tile_px;
    const int x1 = std::min(x0 + g.tile_px, g.width) - 1, y1 = std::min(y0 + g.tile_px, g.height) - 1;
    const std::size_t cap = static_cast<std::size_t>(x1 - x0 + 1) * (y1 - y0 + 1) *
                            static_cast<std::size_t>(context.budget);
    std::size_t n = 0;
    for (const Chunk& c : f.chunks) {
      TileBinReader(c.bins, tile).ForEach([&](std::uint32_t i) {
        const RasterTriangle& t = c.batch.triangles[i];
        const int w = std::min(t.px_max, x1) - std::max(t.px_min, x0) + 1;
        const int h = std::min(t.py_max, y1) - std::max(t.py_min, y0) + 1;
        if (w > 0 && h > 0) n += static_cast<std::size_t>(w) * h;
      });
      if (n >= cap) break;
    }
    bound[static_cast<std::size_t>(tile)] = std::min(n, cap);
  });
  std::size_t total = 0;
  for (std::size_t n : bound) total += n;
  return total;
}

// The tile stage and the gather, one band of tile rows at a time: the
// band's tiles in parallel (their lists in the threads' arenas, reused from
// band to band, so that only the first band's are fresh memory), then the
// band's lists appended to the frame's array in pixel order, one tile row
// span at a time. A band has enough tiles to keep every thread busy.
void RunTilesAndGather(const ABufferFrame& f, const ABufferContext& context, FragmentBuffer& out,
                       FrameListCounts& total, Stats& stats) {
  const TileGrid& g = f.grid;
  std::vector<ABufferTileResult> results(static_cast<std::size_t>(g.num_tiles()));
  ThreadScratch scratch;
  tbb::enumerable_thread_specific<std::vector<ABufferTriangle>> lists;
  tbb::enumerable_thread_specific<std::int64_t> cpu_ns(0);
  const std::size_t pixels = out.num_pixels();
  out.first.assign(pixels + 1, 0);
  out.approximated.assign(pixels, 0);
  out.fragments.clear();
  {
    ScopedTimer timer(stats, "raster.gather");
    ReserveHuge(out.fragments, FragmentBound(f, context));
  }
  const int threads = tbb::this_task_arena::max_concurrency();
  const int band_rows = std::max(1, (8 * threads + g.tiles_x - 1) / std::max(g.tiles_x, 1));
  for (int row0 = 0; row0 < g.tiles_y; row0 += band_rows) {
    const int row1 = std::min(row0 + band_rows, g.tiles_y);
    {
      ScopedTimer timer(stats, "raster.tiles");
      for (ABufferScratch& s : scratch) s.arena.Reset();
      tbb::parallel_for(row0 * g.tiles_x, row1 * g.tiles_x, [&](int tile) {
        const std::int64_t start = ThreadCpuNs();
        std::vector<ABufferTriangle>& list = lists.local();
        list.clear();
        for (const Chunk& c : f.chunks) {
          TileBinReader(c.bins, tile).ForEach([&](std::uint32_t i) {
            list.push_back({&c.batch.triangles[i], c.instance, f.alpha[c.instance]});
          });
        }
        ABufferTileResult& result = results[static_cast<std::size_t>(tile)];
        result.x0 = (tile % g.tiles_x) * g.tile_px;
        result.y0 = (tile / g.tiles_x) * g.tile_px;
        result.x1 = std::min(result.x0 + g.tile_px, g.width) - 1;
        result.y1 = std::min(result.y0 + g.tile_px, g.height) - 1;
        if (context.path == ABufferTilePath::kFast) {
          RasterizeABufferTile(context, list, scratch.local(), result);
        } else {
          RasterizeABufferTileSimple(context, list, scratch.local(), result);
        }
        cpu_ns.local() += ThreadCpuNs() - start;
      });
    }
    ScopedTimer timer(stats, "raster.gather");
    for (int row = row0; row < row1; ++row) {
      const std::size_t first_tile = static_cast<std::size_t>(row) * g.tiles_x;
      std::vector<const Fragment*> cursor(static_cast<std::size_t>(g.tiles_x));
      std::vector<std::size_t> pixel(static_cast<std::size_t>(g.tiles_x), 0);
      for (int tx = 0; tx < g.tiles_x; ++tx) cursor[tx] = results[first_tile + tx].fragments;
      for (int y = results[first_tile].y0; y <= results[first_tile].y1; ++y) {
        for (int tx = 0; tx < g.tiles_x; ++tx) {
          const ABufferTileResult& r = results[first_tile + tx];
          std::size_t n = 0;
          for (int x = r.x0; x <= r.x1; ++x, ++pixel[tx]) {
            out.first[out.PixelIndex(x, y) + 1] = r.counts[pixel[tx]];
            out.approximated[out.PixelIndex(x, y)] = r.approximated[pixel[tx]];
            n += r.counts[pixel[tx]];
          }
          out.fragments.insert(out.fragments.end(), cursor[tx], cursor[tx] + n);
          cursor[tx] += n;
        }
      }
      for (int tx = 0; tx < g.tiles_x; ++tx) {
        ABufferTileResult& r = results[first_tile + tx];
        total.insertions += r.list_counts.insertions;  // summed in tile order
        total.merged += r.list_counts.merged;
        total.culled += r.list_counts.culled;
        total.pool_bytes = std::max(total.pool_bytes, r.pool_bytes);
        r = ABufferTileResult{};
      }
    }
  }
  stats.timings_ms["raster.tiles_cpu"] +=
      static_cast<double>(cpu_ns.combine(std::plus<>())) * 1e-6;
}

// The frame's offsets from the per-pixel counts, and the stats.
void FinishLists(const FrameListCounts& total, FragmentBuffer& out, Stats& stats) {
  ScopedTimer timer(stats, "raster.gather");
  const std::size_t pixels = out.num_pixels();
  std::uint32_t worst = 0;
  for (std::size_t p = 0; p < pixels; ++p) {
    worst = std::max(worst, out.first[p + 1]);
    out.first[p + 1] += out.first[p];
  }
  std::int64_t overflow = 0;
  for (std::uint8_t a : out.approximated) overflow += a;
  // Per pixel: its offset, its approximation flag and its fragments.
  const std::size_t fixed_bytes = sizeof(std::uint32_t) + sizeof(std::uint8_t);
  const std::size_t bytes = out.fragments.size() * sizeof(Fragment) + pixels * fixed_bytes;
  stats.Add("abuffer.fragments", static_cast<std::int64_t>(out.fragments.size()));
  stats.Add("abuffer.insertions", total.insertions);
  stats.Add("abuffer.merged", total.merged);
  stats.Add("abuffer.culled", total.culled);
  stats.Add("abuffer.overflow_pixels", overflow);
  stats.Add("abuffer.memory.bytes", static_cast<std::int64_t>(bytes));
  stats.Add("abuffer.memory.worst_pixel_bytes",
            static_cast<std::int64_t>(worst * sizeof(Fragment) + fixed_bytes));
  stats.Add("abuffer.memory.tile_pool_bytes", static_cast<std::int64_t>(total.pool_bytes));
  char avg[32];
  std::snprintf(avg, sizeof avg, "%.3f", pixels ? static_cast<double>(bytes) / pixels : 0.0);
  stats.info["abuffer.memory.avg_pixel_bytes"] = avg;
}

void RunFrame(ABufferFrame& f, const ABufferContext& context, FragmentBuffer& out, Stats& stats) {
  PlanChunks(f, stats);
  SetupAndBin(f, stats);
  FrameListCounts total;
  RunTilesAndGather(f, context, out, total, stats);
  SetupCounts counts;
  std::int64_t input = 0;
  for (const Chunk& c : f.chunks) AccumulateCounts(counts, c.batch.counts);
  for (const scene::Mesh* mesh : f.meshes)
    input += static_cast<std::int64_t>(mesh->num_triangles());
  AddTriangleCounts(counts, input, stats);
  FinishLists(total, out, stats);
}

}  // namespace

void detail::RasterizeABufferOnPath(const scene::Scene& scene, const RenderOptions& options,
                                    const SamplePattern& pattern, const ABufferTargets& targets,
                                    ABufferTilePath path, Stats& stats) {
  Validate(scene, options, pattern, targets);
  ABufferFrame f;
  f.scene = &scene;
  f.options = &options;
  f.setup = MakeSetupContext(scene, options, pattern);
  f.sample.width = f.setup.width;
  f.sample.subpixel_bits = f.setup.subpixel_bits;
  f.sample.format = options.depth;
  f.sample.sample_x = &f.setup.sample_x;
  f.sample.sample_y = &f.setup.sample_y;
  f.grid = MakeTileGrid(scene.width, scene.height, options.tile_px);
  const TileKernel tile_kernel = ChooseTileKernel(options.isa, SceneWhere(scene));
  f.setup.target = tile_kernel.target;
  ABufferContext context;
  context.sample = &f.sample;
  context.kernel = ChooseMaskKernel(tile_kernel.target, SceneWhere(scene));
  context.depth = ChooseDepthKernel(tile_kernel.target, SceneWhere(scene));
  SampleOffsets offsets;
  FillSampleOffsets(f.sample, offsets);
  context.offsets = &offsets;
  context.budget = options.abuffer_budget;
  context.path = path;
  context.opaque = targets.opaque;
  FragmentBuffer& out = *targets.fragments;
  out.width = scene.width;
  out.height = scene.height;
  out.pattern = pattern;
  out.depth_format = options.depth;
  context.full_mask = out.FullMask();
  AllocateSampleBuffers(scene, pattern.offsets.size(), [&] {
    if (targets.opaque != nullptr) {
      targets.opaque->Reset(scene.width, scene.height, pattern, options.depth);
    }
  });
  for (const char* key :
       {"raster.vertex", "raster.setup", "raster.bin", "raster.tiles", "raster.tiles_cpu",
        "raster.gather"}) {
    stats.timings_ms[key] += 0.0;  // reported even for an empty scene
  }
  const int threads = ResolveThreads(options.threads);
  tbb::task_arena arena(threads);
  arena.execute([&] { RunFrame(f, context, out, stats); });
  stats.counts["threads"] = threads;
  stats.info["engine"] = "abuffer";
  stats.info["isa"] = context.kernel.name;
}

void RasterizeABuffer(const scene::Scene& scene, const RenderOptions& options,
                      const SamplePattern& pattern, const ABufferTargets& targets, Stats& stats) {
  detail::RasterizeABufferOnPath(scene, options, pattern, targets, detail::ABufferTilePath::kFast,
                                 stats);
}

}  // namespace tessera::raster
