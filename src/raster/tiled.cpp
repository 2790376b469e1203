// The tiled engine's frame: passes over bounded groups of triangle chunks:
// parallel setup per chunk (shared with the reference; it transforms the
// vertices its chunk uses, so no clip-space copy of a mesh is ever stored)
// and binning per chunk, then one task per tile replaying the chunks' bins in
// chunk order. Submission order, hence every depth tie, never depends on the
// thread count, the tile size or the scheduling, so the output equals the
// reference's bit for bit.
#include <algorithm>
#include <exception>
#include <memory>
#include <string>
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

// Triangles per chunk: enough to amortize a task and a bin array (one
// uint32 per tile), few enough that a frame has many chunks to balance.
constexpr std::size_t kChunkTriangles = 4096;
// Chunks set up before the tiles consume them: 4 x 4096 RasterTriangles
// (~300 bytes each, ~5 MB) stay mostly in cache between setup and the tile
// stage; measured on sphere_1m, 32 chunks per pass (~40 MB) made the frame
// 1.6x slower.
constexpr std::size_t kPassChunks = 4;

struct Chunk {
  std::uint32_t instance = 0;
  std::size_t begin = 0, end = 0;
};

// Per-chunk storage, reused by every pass (the frame's arena).
struct ChunkState {
  SetupBatch batch;
  ChunkBins bins;
  std::exception_ptr error;
};

struct Frame {
  const scene::Scene* scene = nullptr;
  const RenderOptions* options = nullptr;
  SetupContext context;
  SampleContext sample_context;
  TileGrid grid;
  TileKernel kernel;
  std::vector<std::string> where;             // per instance, for messages
  std::vector<const scene::Mesh*> meshes;     // per instance (validated ones)
  std::vector<glm::dmat4> mvp;                // per instance
  std::vector<Chunk> chunks;
  std::vector<float> hiz_farthest;            // per 8x8 block, with kCullOcclusion
  std::vector<std::uint8_t> hiz_dirty;
  std::exception_ptr instance_error;          // first invalid instance, deferred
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
        f.chunks.push_back(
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

// Sets up and bins chunks [first, first + count) into states[0, count).
void SetupPass(const Frame& f, std::size_t first, std::size_t count,
               std::vector<ChunkState>& states, Stats& stats) {
  {
    ScopedTimer timer(stats, "raster.setup");
    tbb::parallel_for(std::size_t{0}, count, [&](std::size_t k) {
      const Chunk& c = f.chunks[first + k];
      ChunkState& state = states[k];
      state.batch.triangles.clear();
      try {
        const SetupSource source{f.meshes[c.instance], nullptr, c.begin, c.end,
                                 &f.where[c.instance], &f.mvp[c.instance]};
        SetupTriangles(f.context, source, state.batch);
      } catch (...) {
        state.error = std::current_exception();
      }
    });
  }
  for (std::size_t k = 0; k < count; ++k) {  // the first error in submission order
    if (states[k].error) std::rethrow_exception(states[k].error);
  }
  ScopedTimer timer(stats, "raster.bin");
  tbb::parallel_for(std::size_t{0}, count, [&](std::size_t k) {
    BinTriangles(f.grid, states[k].batch.triangles, states[k].bins);
  });
}

// Replays every chunk's bin of each tile, in chunk order, one task per tile.
// The tile reads the chunks' bins in place (no per-tile list); the kernel's
// lane tables are built once per frame, by the first pass.
void TilePass(Frame& f, std::size_t first, std::size_t count,
              const std::vector<ChunkState>& states, VisibilityBuffer& out,
              std::vector<TileCounts>& tile_counts, Stats& stats) {
  ScopedTimer timer(stats, "raster.tiles");
  if (!f.kernel.tables) {
    f.kernel.tables = std::make_shared<const TileTables>(MakeTileTables(f.sample_context));
  }
  std::vector<ChunkView> chunks(count);  // the same views for every tile of the pass
  for (std::size_t k = 0; k < count; ++k) {
    chunks[k] = ChunkView{states[k].batch.triangles.data(), &states[k].bins,
                          f.chunks[first + k].instance};
  }
  const TileGrid& g = f.grid;
  tbb::parallel_for(0, g.num_tiles(), [&](int tile) {
    bool empty = true;
    for (const ChunkView& c : chunks) empty &= c.bins->begin[tile] == c.bins->begin[tile + 1];
    if (empty) return;
    TileInput input;
    input.context = &f.sample_context;
    input.tables = f.kernel.tables.get();
    input.visibility = &out;
    input.tile = tile;
    input.x0 = (tile % g.tiles_x) * g.tile_px;
    input.y0 = (tile / g.tiles_x) * g.tile_px;
    input.x1 = std::min(input.x0 + g.tile_px, g.width) - 1;
    input.y1 = std::min(input.y0 + g.tile_px, g.height) - 1;
    if (!f.hiz_farthest.empty()) {
      // Each tile touches only its own blocks, so tasks never share one.
      input.hiz = HiZ{f.hiz_farthest.data(), f.hiz_dirty.data(),
                      (g.width + kBlockPx - 1) / kBlockPx};
    }
    input.chunks = chunks.data();
    input.num_chunks = chunks.size();
    f.kernel.run(input, tile_counts[tile]);
  });
}

void RunFrame(Frame& f, VisibilityBuffer& out, Stats& stats) {
  PlanChunks(f, stats);
  ComposeMatrices(f);
  std::vector<ChunkState> states(std::min(kPassChunks, f.chunks.size()));
  for (ChunkState& state : states) {
    // One piece per triangle unless clipping fans it: no regrowth (and no
    // copying of the pieces) in the common case.
    state.batch.triangles.reserve(kChunkTriangles);
  }
  std::vector<TileCounts> tile_counts(f.grid.num_tiles());
  SetupCounts counts;
  for (std::size_t first = 0; first < f.chunks.size(); first += kPassChunks) {
    const std::size_t count = std::min(kPassChunks, f.chunks.size() - first);
    SetupPass(f, first, count, states, stats);
    for (std::size_t k = 0; k < count; ++k) {
      AccumulateCounts(counts, states[k].batch.counts);
      states[k].batch.counts = SetupCounts{};
    }
    TilePass(f, first, count, states, out, tile_counts, stats);
  }
  if (f.instance_error) std::rethrow_exception(f.instance_error);
  std::int64_t input = 0;
  for (const scene::Mesh* mesh : f.meshes) {
    input += static_cast<std::int64_t>(mesh->num_triangles());
  }
  AddTriangleCounts(counts, input, stats);
  TileCounts total;  // summed in tile order
  for (const TileCounts& c : tile_counts) {
    total.written += c.written;
    total.blocks_rejected += c.blocks_rejected;
    total.blocks_full += c.blocks_full;
    total.blocks_partial += c.blocks_partial;
    total.direct += c.direct;
    total.blocks_rejected_hiz += c.blocks_rejected_hiz;
    total.direct_rejected_hiz += c.direct_rejected_hiz;
  }
  stats.Add("samples.written", total.written);
  stats.Add("blocks.rejected", total.blocks_rejected);
  stats.Add("blocks.full", total.blocks_full);
  stats.Add("blocks.partial", total.blocks_partial);
  stats.Add("blocks.direct", total.direct);
  stats.Add("blocks.rejected_hiz", total.blocks_rejected_hiz);
  stats.Add("blocks.direct_rejected_hiz", total.direct_rejected_hiz);
}

}  // namespace

void RasterizeTiled(const scene::Scene& scene, const RenderOptions& options,
                    const SamplePattern& pattern, VisibilityBuffer& out, Stats& stats) {
  Frame f;
  f.scene = &scene;
  f.options = &options;
  f.context = MakeSetupContext(scene, options, pattern);
  ValidateTiledOptions(scene, options);
  f.sample_context = SampleContext{f.context.width,     f.context.subpixel_bits,
                                   options.depth,       &f.context.sample_x,
                                   &f.context.sample_y, options.depth_test};
  f.grid = MakeTileGrid(scene.width, scene.height, options.tile_px);
  f.kernel = ChooseTileKernel(options.isa, SceneWhere(scene));
  f.context.target = f.kernel.target;
  AllocateSampleBuffers(scene, pattern.offsets.size(), [&] {
    out.Reset(scene.width, scene.height, pattern, options.depth);
  });
  if ((options.cull & kCullOcclusion) && options.depth_test) {
    // Hierarchical depth starts at the clear depth, which is exact.
    const std::size_t blocks = static_cast<std::size_t>((scene.width + kBlockPx - 1) / kBlockPx) *
                               ((scene.height + kBlockPx - 1) / kBlockPx);
    f.hiz_farthest.assign(blocks, ClearDepth(options.depth));
    f.hiz_dirty.assign(blocks, 0);
  }
  for (const char* key : {"raster.vertex", "raster.setup", "raster.bin", "raster.tiles"}) {
    // Reported even for an empty scene; raster.vertex stays 0: setup
    // transforms each chunk's vertices (its time is in raster.setup).
    stats.timings_ms[key] += 0.0;
  }
  const int threads = ResolveThreads(options.threads);
  tbb::task_arena arena(threads);
  arena.execute([&] { RunFrame(f, out, stats); });
  stats.counts["threads"] = threads;
  stats.info["engine"] = "tiled";
  stats.info["isa"] = f.kernel.name;
}

}  // namespace tessera::raster
