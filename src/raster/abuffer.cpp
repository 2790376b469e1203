// The A-buffer's frame (raster.h RasterizeABuffer): the shared validation,
// setup and binning of every triangle chunk (kept for the whole frame, since
// a tile needs all its opaque triangles before its transparent ones; setup
// transforms the vertices each chunk uses, as the tiled engine's does), then
// per band of tile rows one task per tile into tile-resident fragment pools
// (abuffer_tile.cpp) and the band's lists appended to the frame's in pixel
// order. All of that memory lives in an ABufferWorkspace that a renderer
// keeps between frames.
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/task_arena.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "raster/detail/abuffer_order.h"
#include "raster/detail/abuffer_tile.h"
#include "raster/detail/bin.h"
#include "raster/detail/clusters.h"
#include "raster/detail/frame.h"
#include "raster/detail/prefetch.h"
#include "raster/detail/simd.h"
#include "raster/raster.h"

namespace tessera::raster {

namespace {

using namespace detail;  // NOLINT: this file composes the detail stages

// Triangles per setup task and bin list. Larger than the tiled engine's
// 4096: every set-up triangle is kept for the whole frame, so a one-shot
// frame's chunk arrays are fresh memory, and a chunk of ~300 B × 32768 ≈
// 10 MB spans whole 2 MiB pages that can be backed by huge pages
// (AdviseHugePages). A frame of 1M triangles still has ~30 chunks for the
// setup tasks.
constexpr std::size_t kChunkTriangles = 32768;

// Reserves room for `n` elements; memory it allocates is advised for huge
// pages (kept memory was advised when it was allocated).
template <typename T>
void ReserveHuge(std::vector<T>& v, std::size_t n) {
  if (v.capacity() >= n) return;
  v.reserve(n);
  AdviseHugePages(v.data(), v.capacity() * sizeof(T));
}

struct Chunk {
  std::uint32_t instance = 0;
  std::size_t begin = 0, end = 0;
};

// Per-chunk storage, kept by the workspace for every chunk of the largest
// frame so far.
struct ChunkState {
  SetupBatch batch;
  ChunkBins bins;
  std::size_t box_pixels = 0;  // the pixels of its records' boxes, summed
  std::exception_ptr error;
};

// Per slot of the frame's task arena (this_task_arena::current_thread_index):
// the tile scratch with the arena the thread's tile results live in until
// their band is gathered, the tile's triangle list and the thread's CPU time.
struct ThreadState {
  ABufferScratch scratch;
  FragmentArena gathering;  // the previous band's lists, while they are gathered
  std::vector<ABufferTriangle> list;
  std::int64_t cpu_ns = 0;
};

}  // namespace

// The frame memory a renderer keeps: every vector is cleared or assigned per
// frame, keeping its capacity.
struct ABufferWorkspace::State {
  std::vector<Chunk> chunks;
  std::vector<ChunkState> states;    // per chunk, chunks.size() of them in use
  std::vector<ThreadState> threads;  // per arena slot
  std::vector<ABufferTileResult> results;  // per tile
};

ABufferWorkspace::ABufferWorkspace() : state_(std::make_unique<State>()) {}
ABufferWorkspace::~ABufferWorkspace() = default;
ABufferWorkspace::ABufferWorkspace(ABufferWorkspace&&) noexcept = default;
ABufferWorkspace& ABufferWorkspace::operator=(ABufferWorkspace&&) noexcept = default;

std::size_t ABufferWorkspace::bytes() const {
  const State& m = *state_;
  std::size_t n = m.chunks.capacity() * sizeof(Chunk) +
                  m.states.capacity() * sizeof(ChunkState) +
                  m.threads.capacity() * sizeof(ThreadState) +
                  m.results.capacity() * sizeof(ABufferTileResult);
  for (const ChunkState& c : m.states) {
    n += c.batch.triangles.capacity() * sizeof(RasterTriangle) + c.bins.bytes();
  }
  for (const ThreadState& t : m.threads) {
    const ABufferScratch& s = t.scratch;
    n += s.pool.capacity() * sizeof(Fragment) +
         s.depth.capacity() * (sizeof(float) + sizeof(std::uint32_t)) +
         s.lists.capacity() * sizeof(PixelList) + s.arena.bytes() + t.gathering.bytes() +
         t.list.capacity() * sizeof(ABufferTriangle);
  }
  for (const ABufferTileResult& r : m.results) {
    n += (r.counts.capacity() + r.run_starts.capacity()) * sizeof(std::uint32_t) +
         r.approximated.capacity();
  }
  return n;
}

namespace {

struct ABufferFrame {
  ABufferWorkspace::State* memory = nullptr;
  const scene::Scene* scene = nullptr;
  const RenderOptions* options = nullptr;
  SetupContext setup;
  SampleContext sample;
  TileGrid grid;
  std::vector<std::string> where;
  std::vector<const scene::Mesh*> meshes;
  std::vector<glm::dmat4> mvp;  // per instance
  std::vector<float> alpha;     // per instance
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
  const glm::dmat4 view_projection = ViewProjection(scene, *f.options);
  for (std::size_t i = 0; i < scene.instances.size(); ++i) {
    f.where.push_back(SceneWhere(scene) + ": instance " + std::to_string(i));
    f.meshes.push_back(&InstanceMesh(scene, i, f.where.back()));
    f.mvp.push_back(view_projection * scene.instances[i].model);
    const float opacity = scene.instances[i].material.opacity;
    if (!(opacity >= 0.0f && opacity <= 1.0f)) {
      Fail(f.where.back(), "material opacity " + std::to_string(opacity) + " is not in [0, 1]");
    }
    f.alpha.push_back(opacity);
    const ClusterCull clusters = CullClusters(scene, i, *f.meshes.back(), *f.options);
    AddClusterCounts(clusters, stats);
    for (const TriangleRange& range : clusters.kept) {
      for (std::size_t b = range.begin; b < range.end; b += kChunkTriangles) {
        f.memory->chunks.push_back(
            {static_cast<std::uint32_t>(i), b, std::min(range.end, b + kChunkTriangles)});
      }
    }
  }
}

// Sets up and bins every chunk. Setup transforms the vertices its chunk
// uses into the chunk's window (no whole-mesh clip-space copy), which also
// gives packet setup the screen positions it needs: the same records as
// from a whole-mesh vertex stage, since the arithmetic per vertex is the
// same.
void SetupAndBin(ABufferFrame& f, Stats& stats) {
  const std::vector<Chunk>& chunks = f.memory->chunks;
  std::vector<ChunkState>& states = f.memory->states;
  if (states.size() < chunks.size()) states.resize(chunks.size());
  {
    ScopedTimer timer(stats, "raster.setup");
    tbb::parallel_for(std::size_t{0}, chunks.size(), [&](std::size_t k) {
      const Chunk& c = chunks[k];
      ChunkState& state = states[k];
      state.batch.triangles.clear();
      try {
        const SetupSource source{f.meshes[c.instance], nullptr, c.begin, c.end,
                                 &f.where[c.instance], &f.mvp[c.instance]};
        // One piece per triangle is the common case; clipped triangles that
        // split into more grow the array once.
        ReserveHuge(state.batch.triangles, c.end - c.begin);
        SetupTriangles(f.setup, source, state.batch);
      } catch (...) {
        state.error = std::current_exception();
      }
    });
  }
  for (std::size_t k = 0; k < chunks.size(); ++k) {  // the first error in submission order
    if (states[k].error) std::rethrow_exception(states[k].error);
  }
  ScopedTimer timer(stats, "raster.bin");
  tbb::parallel_for(std::size_t{0}, chunks.size(), [&](std::size_t k) {
    ChunkState& state = states[k];
    BinTriangles(f.grid, state.batch.triangles, state.bins);
    std::size_t pixels = 0;
    for (const RasterTriangle& t : state.batch.triangles) {
      pixels += static_cast<std::size_t>(t.px_max - t.px_min + 1) * (t.py_max - t.py_min + 1);
    }
    state.box_pixels = pixels;
  });
}

// The tiles' counts, summed in tile order, the largest working set, the
// longest list and the pixels that overflowed.
struct FrameListCounts : ListCounts {
  std::size_t pool_bytes = 0;
  std::uint32_t worst = 0;
  std::int64_t overflow_pixels = 0;
};

// CPU time of the calling thread in ns: the tile stage's cost without the
// time other processes of a shared machine take from it (wall time divided
// by threads counts that too).
std::int64_t ThreadCpuNs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return std::int64_t{t.tv_sec} * 1'000'000'000 + t.tv_nsec;
}

// At most as many fragments as the frame can hold: a triangle adds at most
// one fragment to each pixel of its box, and no pixel holds more than the
// budget. Reserved up front, the frame's array takes each band's lists as
// the band finishes and is never moved; pages past the lists' end are
// address space only, never touched. (The boxes are summed while binning
// reads them; a bound per tile from the bins, tighter, cost a pass over
// every bin and record of the frame.)
std::size_t FragmentBound(const ABufferFrame& f, const ABufferContext& context) {
  std::size_t boxes = 0;
  for (std::size_t k = 0; k < f.memory->chunks.size(); ++k) {
    boxes += f.memory->states[k].box_pixels;
  }
  const std::size_t pixels = static_cast<std::size_t>(f.grid.width) * f.grid.height;
  return std::min(boxes, pixels * static_cast<std::size_t>(context.budget));
}

// Runs one tile into the calling thread's scratch and arena.
void RunTile(const ABufferFrame& f, const ABufferContext& context, int tile) {
  const std::int64_t start = ThreadCpuNs();
  ABufferWorkspace::State& m = *f.memory;
  const int slot = tbb::this_task_arena::current_thread_index();
  ThreadState& thread = m.threads[static_cast<std::size_t>(slot)];
  std::vector<ABufferTriangle>& list = thread.list;
  list.clear();
  for (std::size_t k = 0; k < m.chunks.size(); ++k) {
    const std::uint32_t instance = m.chunks[k].instance;
    const RasterTriangle* triangles = m.states[k].batch.triangles.data();
    TileBinReader(m.states[k].bins, tile).ForEach([&](std::uint32_t i) {
      list.push_back({&triangles[i], instance, f.alpha[instance]});
    });
  }
  const TileGrid& g = f.grid;
  ABufferTileResult& result = m.results[static_cast<std::size_t>(tile)];
  result.x0 = (tile % g.tiles_x) * g.tile_px;
  result.y0 = (tile / g.tiles_x) * g.tile_px;
  result.x1 = std::min(result.x0 + g.tile_px, g.width) - 1;
  result.y1 = std::min(result.y0 + g.tile_px, g.height) - 1;
  result.list_counts = ListCounts{};
  if (context.path == ABufferTilePath::kFast) {
    RasterizeABufferTile(context, list, thread.scratch, result);
  } else {
    RasterizeABufferTileSimple(context, list, thread.scratch, result);
  }
  thread.cpu_ns += ThreadCpuNs() - start;
}

// Appends the run [run, run_end) of a tile's lists to the frame's, and asks
// for the next row's run of the same sub-tile, which follows it (a frame row
// reads one run per sub-tile column, more streams than the hardware
// prefetcher follows).
void AppendRun(const Fragment* run, const Fragment* run_end, std::vector<Fragment>& out) {
  const auto* next = reinterpret_cast<const char*>(run_end);
  const std::size_t bytes = static_cast<std::size_t>(run_end - run) * sizeof(Fragment);
  for (std::size_t at = 0; at < bytes; at += 64) PrefetchLine(next + at);
  out.insert(out.end(), run, run_end);
}

// Appends the lists of tile row `row` to the frame's, in pixel order, one
// run of lists contiguous in their tile's fragments at a time (a tile row
// span, or its part in one sub-tile), with each pixel's offset (the lists
// arrive in pixel order, so the offset is the array's size then), and sums
// the row's counts in tile order.
void GatherTileRow(ABufferWorkspace::State& m, const TileGrid& g, int row, FragmentBuffer& out,
                   FrameListCounts& total) {
  const std::size_t first_tile = static_cast<std::size_t>(row) * g.tiles_x;
  const ABufferTileResult* results = m.results.data() + first_tile;
  for (int y = results[0].y0; y <= results[0].y1; ++y) {
    for (int tx = 0; tx < g.tiles_x; ++tx) {
      const ABufferTileResult& r = results[tx];
      const int width = r.x1 - r.x0 + 1;
      const int runs = (width + r.run_px - 1) / r.run_px;
      const std::size_t tile_row = static_cast<std::size_t>(y - r.y0);
      std::size_t pixel = tile_row * width;
      std::size_t offset = out.fragments.size();
      for (int k = 0; k < runs; ++k) {
        const Fragment* run = r.fragments + r.run_starts[tile_row * runs + k];
        const std::size_t begin = offset;
        const int x0 = r.x0 + k * r.run_px, x1 = std::min(x0 + r.run_px - 1, r.x1);
        for (int x = x0; x <= x1; ++x, ++pixel) {
          const std::uint32_t count = r.counts[pixel];
          out.first[out.PixelIndex(x, y)] = static_cast<std::uint32_t>(offset);
          const std::uint8_t flags = r.approximated[pixel];
          out.approximated[out.PixelIndex(x, y)] = flags & kListApproximated;
          if (flags & kListCrossing) {
            out.crossing_pixels.push_back(static_cast<std::uint32_t>(out.PixelIndex(x, y)));
          }
          total.worst = std::max(total.worst, count);
          total.overflow_pixels += flags & kListApproximated;
          offset += count;
        }
        AppendRun(run, run + (offset - begin), out.fragments);
      }
    }
  }
  for (int tx = 0; tx < g.tiles_x; ++tx) {
    const ABufferTileResult& r = results[tx];
    total.insertions += r.list_counts.insertions;
    total.merged += r.list_counts.merged;
    total.culled += r.list_counts.culled;
    total.pool_bytes = std::max(total.pool_bytes, r.pool_bytes);
  }
}

// Milliseconds since `start` (steady clock).
double MsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

// The tile stage and the gather, one band of tile rows at a time: the
// band's tiles in parallel, their lists in the threads' arenas, while the
// previous band's lists are appended to the frame's array (by one thread;
// the others run tiles). Each thread has two arenas, one filled by its
// tiles and one being gathered, swapped from band to band; both are kept
// by the workspace, so that after a first frame no list goes to fresh
// memory. A band has enough tiles to keep every thread busy.
void RunTilesAndGather(const ABufferFrame& f, const ABufferContext& context, FragmentBuffer& out,
                       FrameListCounts& total, Stats& stats) {
  const TileGrid& g = f.grid;
  ABufferWorkspace::State& m = *f.memory;
  const int threads = tbb::this_task_arena::max_concurrency();
  if (m.threads.size() < static_cast<std::size_t>(threads)) m.threads.resize(threads);
  for (ThreadState& t : m.threads) t.cpu_ns = 0;
  m.results.resize(static_cast<std::size_t>(g.num_tiles()));
  const std::size_t pixels = out.num_pixels();
  out.first.resize(pixels + 1);  // every entry is written by the gather
  out.approximated.resize(pixels);
  out.fragments.clear();
  out.crossing_pixels.clear();
  {
    ScopedTimer timer(stats, "raster.gather");
    ReserveHuge(out.fragments, FragmentBound(f, context));
  }
  const int band_rows = std::max(1, (8 * threads + g.tiles_x - 1) / std::max(g.tiles_x, 1));
  double gather_ms = 0.0;  // summed here: the gather runs beside the tiles' timer
  const auto gather = [&](int row0, int row1) {
    const auto start = std::chrono::steady_clock::now();
    for (int row = row0; row < row1; ++row) GatherTileRow(m, g, row, out, total);
    gather_ms += MsSince(start);
  };
  int last0 = 0, last1 = 0;  // the band whose lists wait to be gathered
  int bands = 0;
  for (int row0 = 0; row0 < g.tiles_y; row0 += band_rows, ++bands) {
    const int row1 = std::min(row0 + band_rows, g.tiles_y);
    ScopedTimer timer(stats, "raster.tiles");
    for (ThreadState& t : m.threads) {
      std::swap(t.scratch.arena, t.gathering);
      t.scratch.arena.Reset();  // its lists were gathered with the band before
    }
    tbb::parallel_invoke([&] { gather(last0, last1); },
                         [&] {
                           tbb::parallel_for(row0 * g.tiles_x, row1 * g.tiles_x,
                                             [&](int tile) { RunTile(f, context, tile); });
                         });
    last0 = row0;
    last1 = row1;
  }
  gather(last0, last1);
  if (bands % 2 == 1) {
    // Every frame's first band fills the same arena, so that a frame like
    // the one before uses no arena memory that one did not.
    for (ThreadState& t : m.threads) std::swap(t.scratch.arena, t.gathering);
  }
  out.first[pixels] = static_cast<std::uint32_t>(out.fragments.size());
  stats.timings_ms["raster.gather"] += gather_ms;
  std::int64_t cpu_ns = 0;
  for (const ThreadState& t : m.threads) cpu_ns += t.cpu_ns;
  stats.timings_ms["raster.tiles_cpu"] += static_cast<double>(cpu_ns) * 1e-6;
}

// Under the exact order, the crossing pixels' per-sample depths
// (detail/abuffer_order.h), from the frame's set-up triangles.
CrossingCounts OrderSamples(const ABufferFrame& f, FragmentBuffer& out, Stats& stats) {
  out.crossing_first.clear();
  out.crossing_depth.clear();
  if (out.crossing_pixels.empty()) return {};
  ScopedTimer timer(stats, "raster.order");
  std::vector<TriangleRun> runs;
  for (std::size_t k = 0; k < f.memory->chunks.size(); ++k) {
    const Chunk& c = f.memory->chunks[k];
    const std::vector<RasterTriangle>& t = f.memory->states[k].batch.triangles;
    runs.push_back({c.instance, c.begin, t.data(), t.size()});
  }
  return OrderCrossingPixels(f.sample, runs, out);
}

// The frame's stats from the gathered lists.
void FinishLists(const FrameListCounts& total, const CrossingCounts& crossing, FragmentBuffer& out,
                 Stats& stats) {
  const std::size_t pixels = out.num_pixels();
  // Per pixel: its offset, its approximation flag and its fragments; per
  // crossing pixel its per-sample depths.
  const std::size_t fixed_bytes = sizeof(std::uint32_t) + sizeof(std::uint8_t);
  const std::size_t bytes =
      out.fragments.size() * sizeof(Fragment) + pixels * fixed_bytes + crossing.bytes;
  stats.Add("abuffer.fragments", static_cast<std::int64_t>(out.fragments.size()));
  stats.Add("abuffer.insertions", total.insertions);
  stats.Add("abuffer.merged", total.merged);
  stats.Add("abuffer.culled", total.culled);
  stats.Add("abuffer.overflow_pixels", total.overflow_pixels);
  stats.Add("abuffer.crossing_pixels", crossing.pixels);
  stats.Add("abuffer.samples_ordered", crossing.samples);
  stats.Add("abuffer.memory.crossing_bytes", static_cast<std::int64_t>(crossing.bytes));
  stats.Add("abuffer.memory.bytes", static_cast<std::int64_t>(bytes));
  stats.Add("abuffer.memory.worst_pixel_bytes",
            static_cast<std::int64_t>(total.worst * sizeof(Fragment) + fixed_bytes));
  stats.Add("abuffer.memory.tile_pool_bytes", static_cast<std::int64_t>(total.pool_bytes));
  char avg[32];
  std::snprintf(avg, sizeof avg, "%.3f", pixels ? static_cast<double>(bytes) / pixels : 0.0);
  stats.info["abuffer.memory.avg_pixel_bytes"] = avg;
}

// Per-frame state of the workspace: no chunk, no error left by a failed
// frame.
void StartFrame(ABufferWorkspace::State& m) {
  m.chunks.clear();
  for (ChunkState& state : m.states) {
    state.batch.counts = SetupCounts{};
    state.error = nullptr;
  }
}

void RunFrame(ABufferFrame& f, const ABufferContext& context, FragmentBuffer& out, Stats& stats) {
  StartFrame(*f.memory);
  PlanChunks(f, stats);
  SetupAndBin(f, stats);
  FrameListCounts total;
  RunTilesAndGather(f, context, out, total, stats);
  const CrossingCounts crossing = OrderSamples(f, out, stats);
  SetupCounts counts;
  std::int64_t input = 0;
  for (std::size_t k = 0; k < f.memory->chunks.size(); ++k) {
    AccumulateCounts(counts, f.memory->states[k].batch.counts);
  }
  for (const scene::Mesh* mesh : f.meshes)
    input += static_cast<std::int64_t>(mesh->num_triangles());
  AddTriangleCounts(counts, input, stats);
  FinishLists(total, crossing, out, stats);
}

}  // namespace

void detail::RasterizeABufferOnPath(const scene::Scene& scene, const RenderOptions& options,
                                    const SamplePattern& pattern, const ABufferTargets& targets,
                                    ABufferTilePath path, Stats& stats,
                                    ABufferWorkspace& workspace) {
  Validate(scene, options, pattern, targets);
  ABufferFrame f;
  f.memory = &workspace.state();
  f.scene = &scene;
  f.options = &options;
  f.setup = MakeSetupContext(scene, options, pattern);
  f.setup.fast_depth = false;  // the A-buffer evaluates the exact contract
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
  context.exact_order = options.abuffer_order == ABufferOrder::kExact;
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
  // The A-buffer evaluates the exact contract whatever options.precision says.
  stats.info["precision"] = std::string(ToString(Precision::kExact));
  stats.info["isa"] = context.kernel.name;
}

void detail::RasterizeABufferOnPath(const scene::Scene& scene, const RenderOptions& options,
                                    const SamplePattern& pattern, const ABufferTargets& targets,
                                    ABufferTilePath path, Stats& stats) {
  ABufferWorkspace workspace;
  RasterizeABufferOnPath(scene, options, pattern, targets, path, stats, workspace);
}

void RasterizeABuffer(const scene::Scene& scene, const RenderOptions& options,
                      const SamplePattern& pattern, const ABufferTargets& targets, Stats& stats) {
  ABufferWorkspace workspace;
  RasterizeABuffer(scene, options, pattern, targets, stats, workspace);
}

void RasterizeABuffer(const scene::Scene& scene, const RenderOptions& options,
                      const SamplePattern& pattern, const ABufferTargets& targets, Stats& stats,
                      ABufferWorkspace& workspace) {
  detail::RasterizeABufferOnPath(scene, options, pattern, targets, detail::ABufferTilePath::kFast,
                                 stats, workspace);
}

}  // namespace tessera::raster
