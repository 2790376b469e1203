// Implementation of the shared vocabulary: depth encodings, option parsing,
// stats and atomic file writes.
#include "core/core.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <thread>
#include <utility>
#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace tessera {

void Fail(std::string_view where, std::string_view what) {
  throw Error(std::string(where) + ": " + std::string(what));
}

// --- depth -----------------------------------------------------------------

namespace {

int DepthBits(DepthFormat format) {
  switch (format) {
    case DepthFormat::kU24: return 24;
    case DepthFormat::kU16: return 16;
    default: return 0;
  }
}

}  // namespace

std::string_view ToString(DepthFormat format) {
  switch (format) {
    case DepthFormat::kF32Reversed: return "f32-reversed";
    case DepthFormat::kF32: return "f32";
    case DepthFormat::kU24: return "u24";
    case DepthFormat::kU16: return "u16";
  }
  return "?";
}

std::optional<DepthFormat> ParseDepthFormat(std::string_view text) {
  for (DepthFormat f : {DepthFormat::kF32Reversed, DepthFormat::kF32, DepthFormat::kU24,
                        DepthFormat::kU16}) {
    if (text == ToString(f)) return f;
  }
  return std::nullopt;
}

double WindowDepth(DepthFormat format, double near, double far, double w) {
  if (format == DepthFormat::kF32Reversed) return near * (far - w) / ((far - near) * w);
  return far * (w - near) / ((far - near) * w);
}

float StoreDepth(DepthFormat format, double d) {
  const int bits = DepthBits(format);
  if (bits == 0) return static_cast<float>(d);
  const double levels = std::ldexp(1.0, bits) - 1.0;
  const double clamped = std::fmin(std::fmax(d, 0.0), 1.0);
  return static_cast<float>(std::nearbyint(clamped * levels) / levels);
}

bool DepthCloser(DepthFormat format, float a, float b) {
  return format == DepthFormat::kF32Reversed ? a > b : a < b;
}

float ClearDepth(DepthFormat format) {
  return format == DepthFormat::kF32Reversed ? 0.0f : 1.0f;
}

double DepthResolution(DepthFormat format, double d) {
  const int bits = DepthBits(format);
  if (bits != 0) return 1.0 / (std::ldexp(1.0, bits) - 1.0);
  const float f = static_cast<float>(std::fabs(d));
  return static_cast<double>(std::nextafter(f, 2.0f)) - static_cast<double>(f);
}

// --- engines ---------------------------------------------------------------

namespace {

constexpr std::pair<Isa, std::string_view> kIsaNames[] = {{Isa::kAuto, "auto"},
                                                          {Isa::kScalar, "scalar"},
                                                          {Isa::kSse4, "sse4"},
                                                          {Isa::kAvx2, "avx2"},
                                                          {Isa::kAvx512, "avx512"}};

}  // namespace

std::string_view ToString(Isa isa) {
  for (const auto& [value, name] : kIsaNames) {
    if (value == isa) return name;
  }
  return "auto";
}

std::optional<Isa> ParseIsa(std::string_view text) {
  for (const auto& [value, name] : kIsaNames) {
    if (name == text) return value;
  }
  return std::nullopt;
}

std::string_view ToString(ABufferOrder order) {
  return order == ABufferOrder::kExact ? "exact" : "zmin";
}

std::optional<ABufferOrder> ParseABufferOrder(std::string_view text) {
  if (text == "exact") return ABufferOrder::kExact;
  if (text == "zmin") return ABufferOrder::kZmin;
  return std::nullopt;
}

std::ptrdiff_t FragmentBuffer::CrossingIndex(std::size_t p) const {
  const auto it = std::lower_bound(crossing_pixels.begin(), crossing_pixels.end(), p);
  if (it == crossing_pixels.end() || *it != p) return -1;
  return it - crossing_pixels.begin();
}

void FragmentBuffer::SampleOrder(std::size_t p, int s, std::vector<std::uint32_t>& out) const {
  out.clear();
  const std::uint64_t bit = std::uint64_t{1} << s;
  for (std::uint32_t j = first[p]; j < first[p + 1]; ++j) {
    if (fragments[j].coverage & bit) out.push_back(j);
  }
  const std::ptrdiff_t k = CrossingIndex(p);
  if (k < 0 || out.size() < 2) return;
  const float* depth = crossing_depth.data() + crossing_first[static_cast<std::size_t>(k)];
  const std::size_t samples = pattern.offsets.size();
  const auto at = [&](std::uint32_t j) { return depth[(j - first[p]) * samples + s]; };
  // Ties by ids, as the list's own order; a strict weak order, since the
  // A-buffer never marks a pixel crossing where a depth is NaN.
  std::stable_sort(out.begin(), out.end(), [&](std::uint32_t a, std::uint32_t b) {
    const float da = at(a), db = at(b);
    if (DepthCloser(depth_format, da, db)) return true;
    if (DepthCloser(depth_format, db, da)) return false;
    const Fragment& fa = fragments[a];
    const Fragment& fb = fragments[b];
    if (fa.mesh_id != fb.mesh_id) return fa.mesh_id < fb.mesh_id;
    return fa.prim_id < fb.prim_id;
  });
}

std::string FragmentBuffer::CrossingProblem() const {
  if (crossing_pixels.empty() && crossing_first.size() <= 1 && crossing_depth.empty()) return {};
  const std::size_t n = crossing_pixels.size();
  if (crossing_first.size() != n + 1 || crossing_first.front() != 0 ||
      crossing_first.back() != crossing_depth.size()) {
    return "the per-sample depths of " + std::to_string(n) +
           " crossing pixels are not indexed by " + std::to_string(crossing_first.size()) +
           " offsets";
  }
  const std::size_t samples = pattern.offsets.size();
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t p = crossing_pixels[k];
    if (p >= num_pixels() || (k > 0 && p <= crossing_pixels[k - 1])) {
      return "crossing pixel " + std::to_string(p) + " is out of order or range";
    }
    if (crossing_first[k + 1] - crossing_first[k] != (first[p + 1] - first[p]) * samples) {
      return "crossing pixel " + std::to_string(p) + " has not one depth per fragment and sample";
    }
  }
  for (const float d : crossing_depth) {
    if (std::isnan(d)) return "a crossing pixel's per-sample depth is NaN";
  }
  return {};
}

std::string_view ToString(Precision precision) {
  return precision == Precision::kFast ? "fast" : "exact";
}

Precision ContractOf(const RenderOptions& options) {
  const bool has_fast = options.method != Method::kABuffer && options.method != Method::kHiddenLine;
  return has_fast ? options.precision : Precision::kExact;
}

std::optional<Precision> ParsePrecision(std::string_view text) {
  if (text == "fast") return Precision::kFast;
  if (text == "exact") return Precision::kExact;
  return std::nullopt;
}

std::string_view ToString(Engine engine) {
  return engine == Engine::kTiled ? "tiled" : "reference";
}

std::optional<Engine> ParseEngine(std::string_view text) {
  if (text == "reference") return Engine::kReference;
  if (text == "tiled") return Engine::kTiled;
  return std::nullopt;
}

std::string_view ToString(Method method) {
  switch (method) {
    case Method::kZBuffer: return "zbuffer";
    case Method::kABuffer: return "abuffer";
    case Method::kPainter: return "painter";
    case Method::kBsp: return "bsp";
    case Method::kWarnock: return "warnock";
    case Method::kHiddenLine: return "hidden-line";
  }
  return "?";
}

std::optional<Method> ParseMethod(std::string_view text) {
  for (Method m : {Method::kZBuffer, Method::kABuffer, Method::kPainter, Method::kBsp,
                   Method::kWarnock, Method::kHiddenLine}) {
    if (text == ToString(m)) return m;
  }
  return std::nullopt;
}

// --- samples and buffers ---------------------------------------------------

namespace {

// tessera's 32- and 64-sample patterns (Direct3D defines none): sample k at
// (k mod 16, (a·k + c·floor(k/16)) mod 16) / 16, so each of the 16 columns
// and rows of the 1/16 grid holds count/16 samples (stratified for
// axis-aligned edges). (a, c) = (3, 8) and (1, 2) maximize, over all 256
// pairs with that property, the smallest toroidal distance between two
// samples: sqrt(8)/16 px and sqrt(2)/16 px (docs/abuffer.md).
SamplePattern Lattice(int count, int a, int c) {
  SamplePattern p;
  for (int k = 0; k < count; ++k) {
    p.offsets.emplace_back((k % 16) / 16.0, ((a * k + c * (k / 16)) % 16) / 16.0);
  }
  return p;
}

}  // namespace

SamplePattern SamplePattern::Center() { return SamplePattern{{glm::dvec2(0.5, 0.5)}}; }

std::optional<SamplePattern> SamplePattern::Standard(int count) {
  // Direct3D's standard positions, in 1/16 pixel from the pixel centre
  // (y down, as screen space here).
  static constexpr int kTwo[][2] = {{4, 4}, {-4, -4}};
  static constexpr int kFour[][2] = {{-2, -6}, {6, -2}, {-6, 2}, {2, 6}};
  static constexpr int kEight[][2] = {{1, -3}, {-1, 3}, {5, 1},  {-3, -5},
                                      {-5, 5}, {-7, -1}, {3, 7}, {7, -7}};
  static constexpr int kSixteen[][2] = {{1, 1},   {-1, -3}, {-3, 2}, {4, -1},
                                        {-5, -2}, {2, 5},   {5, 3},  {3, -5},
                                        {-2, 6},  {0, -7},  {-4, -6}, {-6, 4},
                                        {-8, 0},  {7, -4},  {6, 7},  {-7, -8}};
  auto make = [](const auto& table) {
    SamplePattern p;
    for (const auto& o : table) p.offsets.emplace_back((8 + o[0]) / 16.0, (8 + o[1]) / 16.0);
    return p;
  };
  switch (count) {
    case 1: return Center();
    case 2: return make(kTwo);
    case 4: return make(kFour);
    case 8: return make(kEight);
    case 16: return make(kSixteen);
    case 32: return Lattice(32, 3, 8);
    case 64: return Lattice(64, 1, 2);
    default: return std::nullopt;
  }
}

namespace {

// Asks the kernel to back [data, data + bytes) with transparent huge pages
// where the range covers whole 2 MiB pages. A 1080p buffer at one sample is
// 8 MiB per array: with 4 KiB pages its first touch costs ~2000 page faults
// per array, which on a virtualised machine made the clear of a fresh frame
// ~30% of it (perf: exc_page_fault under memset); 2 MiB pages cut the faults
// 512-fold. Advice only: without THP (or off Linux) nothing changes.
void AdviseHugePages(void* data, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

}  // namespace

void* AllocateHugePages(std::size_t bytes) {
  const std::size_t rounded = (bytes + kHugePageBytes - 1) / kHugePageBytes * kHugePageBytes;
  void* data = ::operator new(rounded, std::align_val_t{kHugePageBytes});
  AdviseHugePages(data, rounded);
  return data;
}

void FreeHugePages(void* data, std::size_t bytes) noexcept {
  const std::size_t rounded = (bytes + kHugePageBytes - 1) / kHugePageBytes * kHugePageBytes;
  ::operator delete(data, rounded, std::align_val_t{kHugePageBytes});
}

namespace {

// v.resize(n) without writing (SampleAllocator), keeping v's storage when it
// is large enough (a renderer reusing its frame allocates nothing), else
// freeing it before allocating the new one so that the peak is not old plus
// new.
template <typename T>
void ResizeArray(SampleArray<T>& v, std::size_t n) {
  if (v.capacity() < n) {
    SampleArray<T>().swap(v);
    v.reserve(n);  // huge pages from SampleAllocator when large
  }
  v.resize(n);
}

}  // namespace

void VisibilityBuffer::Reset(int w, int h, const SamplePattern& p, DepthFormat format,
                             bool with_barycentrics) {
  Resize(w, h, p, format, with_barycentrics);
  std::fill(depth.begin(), depth.end(), ClearDepth(format));
  std::fill(mesh_id.begin(), mesh_id.end(), kNoHit);
  std::fill(prim_id.begin(), prim_id.end(), kNoHit);
  std::fill(b1.begin(), b1.end(), 0.0f);
  std::fill(b2.begin(), b2.end(), 0.0f);
}

void VisibilityBuffer::Resize(int w, int h, const SamplePattern& p, DepthFormat format,
                              bool with_barycentrics) {
  width = w;
  height = h;
  pattern = p;
  depth_format = format;
  const std::size_t n = static_cast<std::size_t>(w) * h * p.offsets.size();
  ResizeArray(depth, n);
  ResizeArray(mesh_id, n);
  ResizeArray(prim_id, n);
  ResizeArray(b1, with_barycentrics ? n : 0);
  ResizeArray(b2, with_barycentrics ? n : 0);
}

// --- options ---------------------------------------------------------------

namespace {

struct CullName {
  std::uint32_t flag;
  std::string_view name;
};
constexpr CullName kCullNames[] = {{kCullFrustum, "frustum"},
                                   {kCullBackface, "backface"},
                                   {kCullSmall, "small"},
                                   {kCullOcclusion, "occlusion"}};

}  // namespace

std::optional<std::uint32_t> ParseCull(std::string_view text) {
  if (text == "none") return kCullNone;
  std::uint32_t flags = 0;
  std::size_t begin = 0;
  for (;;) {
    const std::size_t comma = text.find(',', begin);
    const std::string_view word = text.substr(begin, comma - begin);
    bool known = false;
    for (const CullName& c : kCullNames) {
      if (word == c.name) {
        flags |= c.flag;
        known = true;
      }
    }
    if (!known) return std::nullopt;  // also rejects empty words ("a,,b", "a,")
    if (comma == std::string_view::npos) return flags;
    begin = comma + 1;
  }
}

std::string CullToString(std::uint32_t cull) {
  std::string out;
  for (const CullName& c : kCullNames) {
    if ((cull & c.flag) == 0) continue;
    if (!out.empty()) out += ',';
    out += c.name;
  }
  return out.empty() ? "none" : out;
}

// --- stats -----------------------------------------------------------------

void Stats::Merge(const Stats& other) {
  for (const auto& [k, v] : other.timings_ms) timings_ms[k] += v;
  for (const auto& [k, v] : other.counts) counts[k] += v;
  for (const auto& [k, v] : other.info) info[k] = v;
}

namespace {
std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
}  // namespace

ScopedTimer::ScopedTimer(Stats& stats, std::string key)
    : stats_(stats), key_(std::move(key)), start_ns_(NowNs()) {}

ScopedTimer::~ScopedTimer() { stats_.timings_ms[key_] += (NowNs() - start_ns_) * 1e-6; }

int ResolveThreads(int requested) {
  if (requested > 0) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : static_cast<int>(hw);
}

// --- files -----------------------------------------------------------------

void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path& tmp)>& write) {
  namespace fs = std::filesystem;
  // The temporary sits in the target's directory so that rename is atomic
  // (same file system); the pid keeps concurrent writers apart.
  fs::path tmp = path;
  tmp += ".tmp-" + std::to_string(::getpid());
  try {
    write(tmp);
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) Fail(path.string(), "cannot write file: " + ec.message());
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

}  // namespace tessera
