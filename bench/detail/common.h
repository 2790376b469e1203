// What every benchmark binary shares: the canonical workloads made once per
// process, the run mode and thread list tools/bench passes in the environment,
// the CPU's nominal frequency, a frame's Stats turned into Google Benchmark
// counters (per-stage milliseconds, triangles per fate, bytes of the floor),
// the timed frame loop (RunFrames), peak-RSS probes and the common main().
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "api/api.h"
#include "core/core.h"
#include "scene/scene.h"

namespace tessera::bench {

/// How much tools/bench asked for (environment TESSERA_BENCH_MODE).
enum class Mode { kQuick, kDefault, kFull };
Mode RunMode();

/// Thread counts to sweep (environment TESSERA_BENCH_THREADS, comma-separated
/// positive integers; default "1,2"). Throws Error naming the variable on a
/// malformed list.
std::vector<int> ThreadList();

/// The cull set of the end-to-end and scaling frames (environment
/// TESSERA_BENCH_CULL, `none` or a comma-separated set of
/// frustum,backface,small,occlusion as for `tessera render --cull`; default
/// frustum). Throws Error naming the variable on a malformed set.
std::uint32_t CullSet();

/// The largest entry of ThreadList(): the count single-point cases use.
int MaxThreads();

/// A canonical workload (WORKLOADS.md) with its camera at width × height, made
/// once per process (terrain_8m takes seconds to generate).
const scene::Scene& CachedWorkload(const std::string& name, int width, int height);

/// Nominal clock of the CPU in MHz: /proc/cpuinfo's "cpu MHz" of the first
/// processor when present, else a calibration loop (a dependent chain of
/// integer adds, one per cycle on every x86 core since the P6). `calibrated`
/// says which was used.
double NominalMhz(bool* calibrated = nullptr);

/// Bytes a frame must read at least: positions (3 floats per vertex) and
/// indices (3 uint32 per triangle) of every instance's mesh.
std::int64_t MeshBytes(const scene::Scene& scene);

/// Accumulates the stats of every timed frame, so that counters are means
/// per frame rather than one frame's.
class StatsMean {
 public:
  void Add(const Stats& stats);
  /// Sets counters: <timing>_ms for every timings_ms key (dots become
  /// underscores), culled_<reason> for every triangles.culled.* count, and
  /// rasterized, clipped, input, samples_written, blocks_* when present.
  void Report(benchmark::State& state) const;
  const Stats& total() const { return total_; }
  std::int64_t frames() const { return frames_; }

 private:
  Stats total_;
  std::int64_t frames_ = 0;
};

/// The fastest of repetitions: contention on a shared machine only adds time.
double Fastest(const std::vector<double>& v);

/// Adds the "min" statistic to a benchmark family.
void KeepFastest(benchmark::internal::Benchmark* b);

/// Runs inside every timed frame, after Render (e.g. shading); may be empty.
using AfterFrame = std::function<void(api::Frame&)>;

/// The timed loop of a frame benchmark: renders `scene` with `renderer` once
/// per iteration (then `after`), and reports the mean Stats (StatsMean), items
/// = the first mesh's triangles per frame, counters triangles and threads_used,
/// label = the SIMD target ("?" when the frame names none). An Error skips the
/// benchmark with its message and returns nullopt; else the last frame.
std::optional<api::Frame> RunFrames(benchmark::State& state, const api::Renderer& renderer,
                                    const scene::Scene& scene, const AfterFrame& after = {});

/// Returns free heap memory to the system (glibc malloc_trim) and resets the
/// process's peak resident set to the current one (Linux /proc/self/clear_refs
/// "5"); false where that is not possible.
bool ResetPeakRss();
/// Peak and current resident set in bytes (VmHWM, VmRSS of /proc/self/status);
/// -1 when /proc does not say.
double PeakRssBytes();
double CurrentRssBytes();
/// Memory the system could give this process without swapping, in bytes
/// (MemAvailable of /proc/meminfo); -1 when /proc does not say.
double AvailableMemoryBytes();

/// A benchmark binary's main(): initializes Google Benchmark, calls `add`
/// (which registers the cases; an Error there is printed as "<binary>: ..."
/// with exit status 1), runs the cases that match the filter.
int Main(int argc, char** argv, const char* binary, const std::function<void()>& add);

}  // namespace tessera::bench
