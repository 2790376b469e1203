// Memory bandwidth of this machine, the floor of every frame: streaming read
// (sum of 64-bit words), write (fill) and copy of buffers far larger than the
// last-level cache, split into contiguous per-thread ranges (STREAM's method,
// McCalpin 1995). bytes_per_second counts bytes moved (copy: read + written).
// tools/bench_table.py divides each frame's mesh + depth bytes by these rates.
// first_touch writes memory fresh from the system (mmap, 2 MiB pages
// advised as a frame's buffers are): the page faults and the kernel's
// zeroing included, the floor of a fresh process's first frame.
#include <benchmark/benchmark.h>

#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include <sys/mman.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include "detail/common.h"

namespace {

using namespace tessera;  // NOLINT: benchmark glue

// 256 MiB per buffer: ~8x the largest L3 a 2-core slice of a server part has
// (32 MiB), so caches hold a negligible share of the stream.
constexpr std::size_t kBytes = std::size_t{256} << 20;
constexpr std::size_t kWords = kBytes / sizeof(std::uint64_t);

enum class Kind { kRead, kWrite, kCopy, kFirstTouch };

// Fresh memory from the system, 2 MiB pages advised (as core's sample
// arrays are); unmapped when dropped.
class FreshMapping {
 public:
  explicit FreshMapping(std::size_t bytes) : bytes_(bytes) {
    void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    data_ = p == MAP_FAILED ? nullptr : static_cast<std::uint64_t*>(p);
#ifdef MADV_HUGEPAGE
    if (data_ != nullptr) madvise(data_, bytes, MADV_HUGEPAGE);
#endif
  }
  ~FreshMapping() {
    if (data_ != nullptr) munmap(data_, bytes_);
  }
  FreshMapping(const FreshMapping&) = delete;
  FreshMapping& operator=(const FreshMapping&) = delete;
  std::uint64_t* data() const { return data_; }

 private:
  std::size_t bytes_;
  std::uint64_t* data_ = nullptr;
};

// Buffers touched once up front so that page faults are not timed.
std::vector<std::uint64_t>& Buffer(int which) {
  static std::vector<std::uint64_t> buffers[2];
  auto& b = buffers[which];
  if (b.empty()) {
    b.resize(kWords);
    std::iota(b.begin(), b.end(), static_cast<std::uint64_t>(which));
  }
  return b;
}

// Runs body(t, begin, end) over `threads` contiguous word ranges, one per worker.
template <typename Body>
void Split(tbb::task_arena& arena, int threads, const Body& body) {
  arena.execute([&] {
    tbb::parallel_for(0, threads, [&](int t) {
      const std::size_t begin = kWords * static_cast<std::size_t>(t) / threads;
      const std::size_t end = kWords * static_cast<std::size_t>(t + 1) / threads;
      body(t, begin, end);
    });
  });
}

void BM_Memory(benchmark::State& state, Kind kind, int threads) {
  std::vector<std::uint64_t>& a = Buffer(0);
  std::vector<std::uint64_t>& b = Buffer(1);
  tbb::task_arena arena(threads);
  std::vector<std::uint64_t> sums(static_cast<std::size_t>(threads), 0);
  std::uint64_t fill = 1;
  if (kind == Kind::kFirstTouch) {
    // The process's first large mapping also waits for the kernel to
    // assemble free 2 MiB pages (0.6-0.8 GB/s measured for it): a one-off,
    // left out so that the rate is the steady one of every later frame.
    const FreshMapping warm(kBytes);
    if (warm.data() != nullptr) std::fill(warm.data(), warm.data() + kWords, fill);
  }
  for (auto _ : state) {
    if (kind == Kind::kRead) {
      Split(arena, threads, [&](int t, std::size_t begin, std::size_t end) {
        // Four independent accumulators let the adds overlap the loads.
        std::uint64_t s0 = 0, s1 = 0, s2 = 0, s3 = 0;
        std::size_t i = begin;
        for (; i + 4 <= end; i += 4) s0 += a[i], s1 += a[i + 1], s2 += a[i + 2], s3 += a[i + 3];
        for (; i < end; ++i) s0 += a[i];
        sums[static_cast<std::size_t>(t)] = s0 + s1 + s2 + s3;
      });
      benchmark::DoNotOptimize(sums.data());
    } else if (kind == Kind::kFirstTouch) {
      state.PauseTiming();
      auto fresh = std::make_unique<FreshMapping>(kBytes);
      if (fresh->data() == nullptr) {
        state.SkipWithError("mmap failed");
        break;
      }
      state.ResumeTiming();
      ++fill;
      Split(arena, threads, [&](int, std::size_t begin, std::size_t end) {
        std::fill(fresh->data() + begin, fresh->data() + end, fill);
      });
      benchmark::DoNotOptimize(fresh->data());
      benchmark::ClobberMemory();
      state.PauseTiming();
      fresh.reset();
      state.ResumeTiming();
    } else if (kind == Kind::kWrite) {
      ++fill;
      Split(arena, threads, [&](int, std::size_t begin, std::size_t end) {
        std::fill(b.begin() + begin, b.begin() + end, fill);
      });
      benchmark::DoNotOptimize(b.data());
    } else {
      Split(arena, threads, [&](int, std::size_t begin, std::size_t end) {
        std::memcpy(b.data() + begin, a.data() + begin, (end - begin) * sizeof(std::uint64_t));
      });
      benchmark::DoNotOptimize(b.data());
    }
    benchmark::ClobberMemory();
  }
  const std::int64_t moved = static_cast<std::int64_t>(kind == Kind::kCopy ? 2 * kBytes : kBytes);
  state.SetBytesProcessed(state.iterations() * moved);
  state.counters["threads_used"] = threads;
}

void Register() {
  const std::pair<Kind, const char*> kinds[] = {
      {Kind::kRead, "read"},
      {Kind::kWrite, "write"},
      {Kind::kCopy, "copy"},
      {Kind::kFirstTouch, "first_touch"}};
  for (const auto& [kind, name] : kinds) {
    for (const int threads : bench::ThreadList()) {
      const std::string full =
          std::string("BM_Memory/") + name + "/threads:" + std::to_string(threads);
      auto* b = benchmark::RegisterBenchmark(full.c_str(), BM_Memory, kind, threads);
      b->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.3);
      bench::KeepFastest(b);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  return tessera::bench::Main(argc, argv, "memory_bench", Register);
}
