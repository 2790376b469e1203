// The tiled engine's frame: a vertex pass for meshes whose vertex order does
// not follow their triangles, then passes over bounded groups of triangle
// chunks: parallel setup per chunk (shared with the reference; for a mesh in
// index order it transforms the vertices its chunk uses, so no clip-space
// copy of the mesh is stored) and binning per chunk, then one task per tile replaying the chunks'
// bins in chunk order. Submission order, hence every depth tie, never depends on the thread count,
// the tile size or the scheduling, so the output equals the reference's bit for bit. Each tile
// clears its own samples on its first visit, while they are in cache, and a last pass clears the
// tiles no triangle touched, so the frame's buffer is written once; the frame's other memory lives
// in a TiledWorkspace that a renderer keeps between frames. Under the fast contract setup stores
// 32-byte records (64 bytes for the few triangles too wide for them).
#include <algorithm>
#include <chrono>
#include <exception>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "raster/detail/bin.h"
#include "raster/detail/clusters.h"
#include "raster/detail/frame.h"
#include "raster/detail/setup.h"
#include "raster/detail/simd.h"
#include "raster/detail/tiled.h"
#include "raster/detail/vertex.h"
#include "raster/raster.h"

namespace tessera::raster {

namespace {

using namespace detail;  // NOLINT: this file composes the detail stages

// The stages the frame's stats time (docs/performance.md): each is
// reported even for an empty scene, and raster.other takes the rest.
constexpr const char* kStageKeys[] = {"raster.vertex", "raster.frontend", "raster.bin",
                                      "raster.backend"};

// Triangles per chunk: enough to amortize a task and a bin array (one
// uint32 per tile), few enough that a frame has many chunks to balance.
constexpr std::size_t kChunkTriangles = 4096;
// Set-up records per pass: the chunks of a pass are set up and binned, then
// every tile replays them with its samples in cache, so a pass must be small
// enough for its records to stay cached between setup and the tile stage
// (32 chunks, ~40 MB, made sphere_1m 1.6x slower) and large enough that the
// per-pass cost of visiting a tile (its bins' bounds in every chunk, its
// samples' cache lines) is amortized over many triangles. Measured as CPU
// time per frame (renderer and frame reused, 4 frames per process, load
// 10-13 on 2 cores, so +-15% per run), bound 4 / 8 / 16 / 32 chunks of
// 4096 280-byte records (4.6 / 9 / 18 / 37 MB), mean of 8 runs at 1 and
// 2 threads: soup_1m 1006 / 943 / 902 / 854 ms, sphere_1m 170 / 179 / 176 /
// 171 ms, terrain_2m flat within noise. A bound in bytes rather than chunks
// keeps a pass's footprint when records shrink, and packs the short chunks
// that cluster culling leaves.
constexpr std::size_t kPassRecordBytes = std::size_t{16} << 20;

struct Chunk {
  std::uint32_t instance = 0;
  std::size_t begin = 0, end = 0;
};

// Per-chunk storage, reused by every pass and, through the workspace, by
// every frame (the renderer's arena).
struct ChunkState {
  SetupBatch batch;
  ChunkBins bins;
  std::exception_ptr error;
};

}  // namespace

// Small records of this many chunks share one 2 MiB huge page.
constexpr std::size_t kChunksPerHugePage = kHugePageBytes / (kChunkTriangles * sizeof(SmallRecord));
static_assert(kChunksPerHugePage * kChunkTriangles * sizeof(SmallRecord) == kHugePageBytes);

// One huge page of small-record slices (raw storage: the chunks' vectors
// construct their records in it).
struct RecordPage {
  void* data = AllocateHugePages(kHugePageBytes);
  RecordPage() = default;
  RecordPage(const RecordPage&) = delete;
  RecordPage& operator=(const RecordPage&) = delete;
  ~RecordPage() { FreeHugePages(data, kHugePageBytes); }
  SmallRecord* Slice(std::size_t i) const {
    return static_cast<SmallRecord*>(data) + i * kChunkTriangles;
  }
};

// The frame memory a renderer keeps: every vector is cleared or assigned per
// frame, keeping its capacity.
struct TiledWorkspace::State {
  // Declared before `states`, whose compact vectors live in them.
  std::vector<std::unique_ptr<RecordPage>> record_pages;
  std::vector<Chunk> chunks;
  std::vector<ChunkState> states;   // per chunk of the largest pass so far
  std::vector<ChunkView> views;     // the current pass's chunks, as tiles read them
  std::vector<TileCounts> tile_counts;
  std::vector<std::uint8_t> cleared;  // per tile: its samples were cleared this frame
  // Per worker: the vertex window a chunk's setup uses while it runs (a
  // window per chunk of a pass would be megabytes of scratch to fault in).
  std::vector<VertexWindow> windows;
  // Per instance whose index order is not local: its whole mesh from the
  // frame's vertex pass (RunVertexPass).
  std::vector<MeshVertices> mesh_vertices;
  std::vector<std::vector<TileSpan>> spans;  // per worker: the binning's scratch
  std::vector<double> bin_ms;                 // per worker: binning time of a pass
  std::vector<double> vertex_ms;              // per worker: vertex-stage time of a pass
};

TiledWorkspace::TiledWorkspace() : state_(std::make_unique<State>()) {}
TiledWorkspace::~TiledWorkspace() = default;
TiledWorkspace::TiledWorkspace(TiledWorkspace&&) noexcept = default;
TiledWorkspace& TiledWorkspace::operator=(TiledWorkspace&&) noexcept = default;

std::size_t TiledWorkspace::bytes() const {
  const State& m = *state_;
  std::size_t n = m.record_pages.size() * kHugePageBytes + m.chunks.capacity() * sizeof(Chunk) +
                  m.states.capacity() * sizeof(ChunkState) +
                  m.views.capacity() * sizeof(ChunkView) +
                  m.tile_counts.capacity() * sizeof(TileCounts) + m.cleared.capacity();
  for (const std::vector<TileSpan>& spans : m.spans) n += spans.capacity() * sizeof(TileSpan);
  const auto clip_bytes = [](const ClipSpaceVertices& c) {
    return c.x.capacity() * 4 * sizeof(double) + c.outcode.capacity() * 4;
  };
  for (const VertexWindow& w : m.windows) {
    n += clip_bytes(w.clip) +
         w.screen.fx.capacity() * (2 * sizeof(std::int64_t) + 4 * sizeof(double)) +
         w.used.capacity();
  }
  for (const MeshVertices& v : m.mesh_vertices) {
    n += clip_bytes(v.clip) + v.records.capacity() * sizeof(ScreenRecord);
  }
  for (const ChunkState& c : m.states) {
    // Compact records in a record page are counted with the page.
    const bool in_page = c.batch.small.data() == c.batch.small.get_allocator().slice;
    n += c.batch.triangles.capacity() * sizeof(RasterTriangle) +
         (in_page ? 0 : c.batch.small.capacity() * sizeof(SmallRecord)) +
         c.batch.compact.capacity() * sizeof(CompactTriangle) + c.bins.bytes();
  }
  return n;
}

namespace {

struct Frame {
  TiledWorkspace::State* memory = nullptr;
  const scene::Scene* scene = nullptr;
  const RenderOptions* options = nullptr;
  SetupContext context;
  SampleContext sample_context;
  TileGrid grid;
  TileKernel kernel;
  std::vector<std::string> where;             // per instance, for messages
  std::vector<const scene::Mesh*> meshes;     // per instance (validated ones)
  std::vector<glm::dmat4> mvp;                // per instance
  std::vector<const MeshVertices*> vertices;  // per instance: the vertex pass's, or null
  std::exception_ptr instance_error;          // first invalid instance, deferred
  int threads = 1;                            // workers of the frame's arena
};

void ValidateTiledOptions(const scene::Scene& scene, const RenderOptions& options) {
  if (options.tile_px < kBlockPx || options.tile_px > 1024 || options.tile_px % kBlockPx != 0) {
    Fail(SceneWhere(scene), "tile size is " + std::to_string(options.tile_px) +
                                " px; use a multiple of 8 from 8 to 1024 (32, 64, 128 are "
                                "typical)");
  }
  if (options.threads < 0) {
    Fail(SceneWhere(scene), "threads is " + std::to_string(options.threads) +
                                "; use 0 (all hardware threads) or a positive count");
  }
}

// Validates instances in order, as the reference does, but defers an error
// so that an earlier instance's bad triangle is reported first, as there.
void PlanChunks(Frame& f, Stats& stats) {
  const scene::Scene& scene = *f.scene;
  const std::string where = SceneWhere(scene);
  for (std::size_t i = 0; i < scene.instances.size(); ++i) {
    f.where.push_back(where + ": instance " + std::to_string(i));
    try {
      f.meshes.push_back(&InstanceMesh(scene, i, f.where.back()));
    } catch (const Error&) {
      f.instance_error = std::current_exception();
      return;
    }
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

void ComposeMatrices(Frame& f) {
  const glm::dmat4 view_projection = ViewProjection(*f.scene, *f.options);
  for (std::size_t i = 0; i < f.meshes.size(); ++i) {
    f.mvp.push_back(view_projection * f.scene->instances[i].model);
  }
}

// Chunks of an instance whose windows are sampled to tell whether its index
// order is local (a shuffled mesh is non-local in nearly every chunk).
constexpr std::size_t kSampledChunks = 8;
// The most vertices the vertex pass holds for a frame (68 bytes each: clip
// position and outcode, and the screen record); an
// instance beyond that gets a slot per corner in its chunks' windows.
constexpr std::size_t kVertexPassMaxVertices = std::size_t{1} << 23;
// Vertices per task of the vertex pass.
constexpr std::size_t kMeshVertexBlock = 4096;

// Whether the instance of chunks [first, end) takes the frame's vertex pass:
// its sampled chunks' windows want a slot per corner, and the mesh has no
// more vertices than its kept triangles have corners.
bool NeedsVertexPass(const Frame& f, std::size_t first, std::size_t end) {
  const std::vector<Chunk>& chunks = f.memory->chunks;
  const scene::Mesh& mesh = *f.meshes[chunks[first].instance];
  std::size_t corners = 0;
  for (std::size_t k = first; k < end; ++k) corners += 3 * (chunks[k].end - chunks[k].begin);
  if (mesh.num_vertices() > corners) return false;
  const std::size_t step = std::max<std::size_t>(1, (end - first) / kSampledChunks);
  for (std::size_t k = first; k < end; k += step) {
    if (WindowIsPerCorner(f.context, mesh, chunks[k].begin, chunks[k].end)) return true;
  }
  return false;
}

// The frame's vertex pass: each instance whose index order is not local
// has its whole mesh transformed once, in parallel, instead of three times
// per triangle (a slot per corner); a mesh in index order keeps its chunks'
// windows, which transform the same vertices while they are in cache.
void RunVertexPass(Frame& f, Stats& stats) {
  ScopedTimer timer(stats, "raster.vertex");
  const std::vector<Chunk>& chunks = f.memory->chunks;
  std::vector<MeshVertices>& store = f.memory->mesh_vertices;
  f.vertices.assign(f.meshes.size(), nullptr);
  std::vector<std::uint32_t> passed;  // instances that take the pass, in order
  std::size_t total = 0;
  // The records keep no 1/w: only compact records are set up from them.
  for (std::size_t first = 0; f.context.compact && first < chunks.size();) {
    std::size_t end = first;
    while (end < chunks.size() && chunks[end].instance == chunks[first].instance) ++end;
    const std::uint32_t instance = chunks[first].instance;
    const std::size_t n = f.meshes[instance]->num_vertices();
    if (total + n <= kVertexPassMaxVertices && NeedsVertexPass(f, first, end)) {
      if (store.size() <= passed.size()) store.emplace_back();
      store[passed.size()].Resize(n);
      passed.push_back(instance);
      total += n;
    }
    first = end;
  }
  for (std::size_t k = 0; k < passed.size(); ++k) f.vertices[passed[k]] = &store[k];
  stats.Add("vertices.pass", static_cast<std::int64_t>(total));
  std::vector<std::pair<std::uint32_t, std::size_t>> blocks;  // (pass index, first vertex)
  for (std::size_t k = 0; k < passed.size(); ++k) {
    for (std::size_t v = 0; v < f.meshes[passed[k]]->num_vertices(); v += kMeshVertexBlock) {
      blocks.emplace_back(static_cast<std::uint32_t>(k), v);
    }
  }
  tbb::parallel_for(std::size_t{0}, blocks.size(), [&](std::size_t b) {
    const auto [k, v] = blocks[b];
    const scene::Mesh& mesh = *f.meshes[passed[k]];
    MeshVertexRange(f.context, mesh, f.mvp[passed[k]], v,
                    std::min(mesh.num_vertices(), v + kMeshVertexBlock), store[k]);
  });
}

// Sets up and bins chunks [first, first + count) into states[0, count).
// Bins chunk k's records into its bins, with the worker's tile-span scratch.
void BinChunk(const Frame& f, ChunkState& state, std::size_t slot) {
  ChunkBins& bins = state.bins;
  std::vector<TileSpan>* spans = slot < f.memory->spans.size() ? &f.memory->spans[slot] : nullptr;
  if (spans) std::swap(bins.rects, *spans);
  if (f.context.compact) {
    BinTriangles(f.grid, f.context.subpixel_bits, state.batch.small, state.batch.compact, bins);
  } else {
    BinTriangles(f.grid, state.batch.triangles, bins);
  }
  if (spans) std::swap(bins.rects, *spans);
}

// Sets up and bins chunks [first, first + count) into states[0, count): one
// task per chunk does both, so the records are binned while they are still
// in the worker's cache. The stats split the loop's time by CPU time:
// raster.vertex and raster.bin get the vertex stage's and the binning's CPU
// time over the workers, raster.frontend the rest.
void SetupPass(const Frame& f, std::size_t first, std::size_t count,
               std::vector<ChunkState>& states, Stats& stats) {
  std::vector<double>& bin_ms = f.memory->bin_ms;
  std::vector<double>& vertex_ms = f.memory->vertex_ms;
  bin_ms.assign(f.memory->windows.size() + 1, 0.0);
  vertex_ms.assign(f.memory->windows.size() + 1, 0.0);
  const auto start = std::chrono::steady_clock::now();
  tbb::parallel_for(std::size_t{0}, count, [&](std::size_t k) {
    const Chunk& c = f.memory->chunks[first + k];
    ChunkState& state = states[k];
    state.batch.triangles.clear();
    state.batch.small.clear();
    state.batch.compact.clear();
    // The worker's scratch for the duration of this chunk: its vertex
    // window and its tile spans.
    const auto slot = std::min(static_cast<std::size_t>(tbb::this_task_arena::current_thread_index()),
                               f.memory->windows.size());
    VertexWindow* window = slot < f.memory->windows.size() ? &f.memory->windows[slot] : nullptr;
    if (window) std::swap(state.batch.window, *window);
    state.batch.vertex_ms = 0.0;
    try {
      const MeshVertices* whole = f.vertices[c.instance];
      const SetupSource source{f.meshes[c.instance],
                               whole ? &whole->clip : nullptr,
                               c.begin,
                               c.end,
                               &f.where[c.instance],
                               &f.mvp[c.instance],
                               whole ? whole->records.data() : nullptr};
      SetupTriangles(f.context, source, state.batch);
    } catch (...) {
      state.error = std::current_exception();
    }
    if (window) std::swap(state.batch.window, *window);
    vertex_ms[slot] += state.batch.vertex_ms;
    if (state.error) return;
    const auto bin_start = std::chrono::steady_clock::now();
    BinChunk(f, state, slot);
    bin_ms[slot] += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() -
                                                              bin_start)
                        .count();
  });
  const double loop_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  double bin_cpu_ms = 0.0, vertex_cpu_ms = 0.0;
  for (const double ms : bin_ms) bin_cpu_ms += ms;
  for (const double ms : vertex_ms) vertex_cpu_ms += ms;
  const double workers = static_cast<double>(f.threads);
  const double bin_share = std::min(loop_ms, bin_cpu_ms / workers);
  const double vertex_share = std::min(loop_ms - bin_share, vertex_cpu_ms / workers);
  stats.timings_ms["raster.vertex"] += vertex_share;
  stats.timings_ms["raster.bin"] += bin_share;
  stats.timings_ms["raster.frontend"] += loop_ms - bin_share - vertex_share;
  for (std::size_t k = 0; k < count; ++k) {  // the first error in submission order
    if (states[k].error) std::rethrow_exception(states[k].error);
  }
}

// A tile's pixel rectangle (inclusive, clipped by the viewport).
PixelRect TileRect(const TileGrid& g, int tile) {
  PixelRect r;
  r.x0 = (tile % g.tiles_x) * g.tile_px;
  r.y0 = (tile / g.tiles_x) * g.tile_px;
  r.x1 = std::min(r.x0 + g.tile_px, g.width) - 1;
  r.y1 = std::min(r.y0 + g.tile_px, g.height) - 1;
  return r;
}

// Sets the samples of pixels `r` to what VisibilityBuffer::Reset leaves
// (the clear depth, no hit, zero barycentrics). A tile's row of samples is
// contiguous, so each array is filled row by row.
void ClearRect(const PixelRect& r, VisibilityBuffer& out) {
  const float depth = ClearDepth(out.depth_format);
  const std::size_t samples = out.pattern.offsets.size();
  const std::size_t n = static_cast<std::size_t>(r.x1 - r.x0 + 1) * samples;
  for (int y = r.y0; y <= r.y1; ++y) {
    const std::size_t i = out.Index(r.x0, y, 0);
    std::fill_n(out.depth.data() + i, n, depth);
    std::fill_n(out.mesh_id.data() + i, n, kNoHit);
    std::fill_n(out.prim_id.data() + i, n, kNoHit);
  }
}

// Clears every tile no pass visited: after this, every sample of `out` holds
// what the reference leaves there.
void ClearUnvisitedTiles(const Frame& f, VisibilityBuffer& out) {
  const std::vector<std::uint8_t>& cleared = f.memory->cleared;
  tbb::parallel_for(0, f.grid.num_tiles(), [&](int tile) {
    if (!cleared[tile]) ClearRect(TileRect(f.grid, tile), out);
  });
}

// Replays every chunk's bin of each tile, in chunk order, one task per tile.
// The tile reads the chunks' bins in place (no per-tile list); the kernel's
// lane tables are built once per frame, by the first pass; a tile's first
// visit clears its samples.
void TilePass(Frame& f, std::size_t first, std::size_t count,
              const std::vector<ChunkState>& states, VisibilityBuffer& out, Stats& stats) {
  ScopedTimer timer(stats, "raster.backend");
  if (!f.kernel.tables) {
    f.kernel.tables = std::make_shared<const TileTables>(MakeTileTables(f.sample_context));
  }
  std::vector<ChunkView>& chunks = f.memory->views;  // the same views for every tile of the pass
  chunks.resize(count);
  for (std::size_t k = 0; k < count; ++k) {
    const SetupBatch& batch = states[k].batch;
    chunks[k] =
        ChunkView{batch.triangles.data(), f.context.compact ? batch.compact.data() : nullptr,
                  f.context.compact ? batch.small.data() : nullptr, &states[k].bins,
                  f.memory->chunks[first + k].instance};
  }
  std::vector<TileCounts>& tile_counts = f.memory->tile_counts;
  std::vector<std::uint8_t>& cleared = f.memory->cleared;
  const TileGrid& g = f.grid;
  tbb::parallel_for(0, g.num_tiles(), [&](int tile) {
    bool empty = true;
    for (const ChunkView& c : chunks) empty &= TileBinReader(*c.bins, tile).done();
    if (empty) return;
    const PixelRect rect = TileRect(g, tile);
    if (!cleared[tile]) {
      // The first visit clears the tile's samples, which the kernel then
      // reads from cache (tile-resident depth) instead of from memory.
      ClearRect(rect, out);
      cleared[tile] = 1;
    }
    TileInput input;
    input.context = &f.sample_context;
    input.tables = f.kernel.tables.get();
    input.visibility = &out;
    input.tile = tile;
    input.x0 = rect.x0;
    input.y0 = rect.y0;
    input.x1 = rect.x1;
    input.y1 = rect.y1;
    input.viewport_height = g.height;
    input.early_depth = f.options->hierarchical_depth && f.options->depth_test;
    input.chunks = chunks.data();
    input.num_chunks = chunks.size();
    f.kernel.run(input, tile_counts[tile]);
  });
}

// The end of the pass that starts at chunk `first`: the chunks whose set-up
// records (one per triangle unless clipping fans it, of either kind) fit
// kPassRecordBytes, at least one.
std::size_t PassEnd(const std::vector<Chunk>& chunks, std::size_t first, bool compact) {
  // Wide records (a stub and 64 bytes) are few: counted as small ones.
  const std::size_t per_record = compact ? sizeof(SmallRecord) : sizeof(RasterTriangle);
  const auto record_bytes = [&](std::size_t k) {
    return (chunks[k].end - chunks[k].begin) * per_record;
  };
  std::size_t bytes = record_bytes(first);
  std::size_t last = first + 1;
  while (last < chunks.size() && bytes + record_bytes(last) <= kPassRecordBytes) {
    bytes += record_bytes(last++);
  }
  return last;
}

// Per-frame state of the workspace: no chunk, no tile visited, counters and
// hierarchical depth at their start values, no error left by a failed frame.
void StartFrame(Frame& f) {
  TiledWorkspace::State& m = *f.memory;
  m.chunks.clear();
  for (ChunkState& state : m.states) {
    state.batch.counts = SetupCounts{};
    state.error = nullptr;
  }
  m.tile_counts.assign(f.grid.num_tiles(), TileCounts{});
  m.cleared.assign(f.grid.num_tiles(), 0);
}

void RunPasses(Frame& f, VisibilityBuffer& out, SetupCounts& counts, Stats& stats) {
  const std::vector<Chunk>& chunks = f.memory->chunks;
  std::vector<ChunkState>& states = f.memory->states;
  stats.Add("bins.refs", 0);  // reported even for an empty frame
  stats.Add("bins.large", 0);
  for (std::size_t first = 0; first < chunks.size();) {
    const std::size_t count = PassEnd(chunks, first, f.context.compact) - first;
    while (states.size() < count) {
      // One piece per triangle unless clipping fans it: no regrowth (and no
      // copying of the pieces) in the common case.
      const std::size_t index = states.size();
      SetupBatch& batch = states.emplace_back().batch;
      if (f.context.compact) {
        // The chunk's records in its slice of a huge page (fresh frames fault
        // them in 512 times faster than 4 KiB pages).
        std::vector<std::unique_ptr<RecordPage>>& pages = f.memory->record_pages;
        if (index / kChunksPerHugePage >= pages.size()) {
          pages.push_back(std::make_unique<RecordPage>());
        }
        batch.small = SmallVector(SliceAllocator<SmallRecord>(
            pages[index / kChunksPerHugePage]->Slice(index % kChunksPerHugePage), kChunkTriangles));
        batch.small.reserve(kChunkTriangles);
      } else {
        batch.triangles.reserve(kChunkTriangles);
      }
    }
    SetupPass(f, first, count, states, stats);
    for (std::size_t k = 0; k < count; ++k) {
      AccumulateCounts(counts, states[k].batch.counts);
      states[k].batch.counts = SetupCounts{};
      stats.Add("bins.refs", static_cast<std::int64_t>(states[k].bins.refs.size()));
      stats.Add("bins.large", states[k].bins.num_large);
      if (f.context.compact) {
        const SetupBatch& batch = states[k].batch;
        const auto wide = static_cast<std::int64_t>(batch.compact.size());
        stats.Add("records.small", static_cast<std::int64_t>(batch.small.size()) - wide);
        stats.Add("records.wide", wide);
        stats.Add("records.full", static_cast<std::int64_t>(batch.triangles.size()));
      }
    }
    TilePass(f, first, count, states, out, stats);
    first += count;
  }
}

void RunFrame(Frame& f, VisibilityBuffer& out, Stats& stats) {
  StartFrame(f);
  PlanChunks(f, stats);
  ComposeMatrices(f);
  RunVertexPass(f, stats);
  SetupCounts counts;
  try {
    RunPasses(f, out, counts, stats);
  } catch (...) {
    // The buffer was never cleared as a whole: leave no stale samples
    // behind, as a reference frame that failed leaves none.
    ClearUnvisitedTiles(f, out);
    throw;
  }
  {
    ScopedTimer timer(stats, "raster.backend");
    ClearUnvisitedTiles(f, out);
  }
  if (f.instance_error) std::rethrow_exception(f.instance_error);
  std::int64_t input = 0;
  for (const scene::Mesh* mesh : f.meshes) {
    input += static_cast<std::int64_t>(mesh->num_triangles());
  }
  AddTriangleCounts(counts, input, stats);
  TileCounts total;  // summed in tile order
  for (const TileCounts& c : f.memory->tile_counts) {
    total += c;
  }
  stats.Add("samples.written", total.written);
  stats.Add("blocks.rejected", total.blocks_rejected);
  stats.Add("blocks.full", total.blocks_full);
  stats.Add("blocks.partial", total.blocks_partial);
  stats.Add("blocks.direct", total.direct);
  stats.Add("blocks.narrow", total.narrow);
  stats.Add("blocks.narrow_rejected_hiz", total.narrow_rejected_hiz);
  stats.Add("blocks.rows32", total.rows32);
  stats.Add("blocks.direct32", total.direct32);
  stats.Add("blocks.rejected_hiz", total.blocks_rejected_hiz);
  stats.Add("blocks.rows32_behind", total.rows32_behind);
}

}  // namespace

void RasterizeTiled(const scene::Scene& scene, const RenderOptions& options,
                    const SamplePattern& pattern, VisibilityBuffer& out, Stats& stats) {
  TiledWorkspace workspace;
  RasterizeTiled(scene, options, pattern, out, stats, workspace);
}

void RasterizeTiled(const scene::Scene& scene, const RenderOptions& options,
                    const SamplePattern& pattern, VisibilityBuffer& out, Stats& stats,
                    TiledWorkspace& workspace) {
  Frame f;
  f.memory = workspace.state_.get();
  f.scene = &scene;
  f.options = &options;
  f.context = MakeSetupContext(scene, options, pattern);
  f.context.compact = f.context.fast_depth;
  ValidateTiledOptions(scene, options);
  f.sample_context = SampleContext{f.context.width,     f.context.subpixel_bits,
                                   options.depth,       &f.context.sample_x,
                                   &f.context.sample_y, options.depth_test,
                                   options.precision};
  f.grid = MakeTileGrid(scene.width, scene.height, options.tile_px);
  f.kernel = ChooseTileKernel(options.isa, SceneWhere(scene));
  f.context.target = f.kernel.target;
  AllocateSampleBuffers(scene, pattern.offsets.size(), [&] {
    // Sized, not cleared: the tiles clear their own samples (RunFrame).
    out.Resize(scene.width, scene.height, pattern, options.depth, /*with_barycentrics=*/false);
  });
  for (const char* key : kStageKeys) stats.timings_ms[key] += 0.0;  // even for an empty scene
  double stages_before = 0.0;
  for (const char* key : kStageKeys) stages_before += stats.timings_ms[key];
  const auto start = std::chrono::steady_clock::now();
  const int threads = ResolveThreads(options.threads);
  f.threads = threads;
  f.memory->windows.resize(static_cast<std::size_t>(threads));
  f.memory->spans.resize(static_cast<std::size_t>(threads));
  tbb::task_arena arena(threads);
  arena.execute([&] { RunFrame(f, out, stats); });
  // raster.other: the frame's raster time outside the four stages (clusters,
  // planning, the clear of tiles no triangle touched, counters).
  double stages_after = 0.0;
  for (const char* key : kStageKeys) stages_after += stats.timings_ms[key];
  const double total =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  stats.timings_ms["raster.other"] += std::max(0.0, total - (stages_after - stages_before));
  stats.counts["threads"] = threads;
  stats.info["engine"] = "tiled";
  stats.info["isa"] = f.kernel.name;
  stats.info["precision"] = std::string(ToString(options.precision));
}

}  // namespace tessera::raster
