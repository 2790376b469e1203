// core: the vocabulary every stage shares. Errors, depth formats, the sample
// pattern, the VisibilityBuffer that every visibility method writes, render
// options and per-frame stats. Nothing here knows about any other module.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

namespace tessera {

/// Every user-facing failure: bad input, bad options, library errors. The
/// message names where (file, key, face...) and what is wrong.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

/// Throws Error("<where>: <what>").
[[noreturn]] void Fail(std::string_view where, std::string_view what);

// ---------------------------------------------------------------------------
// Depth formats
// ---------------------------------------------------------------------------

/// How depth is stored per sample. All formats map view depth w (= -z_view,
/// the clip-space w) to a window depth d in [0,1] that is affine in 1/w, so
/// it interpolates linearly in screen space:
///   standard (f32, u24, u16): d = f (w - n) / ((f - n) w)   near→0, far→1
///   reversed (f32-reversed):  d = n (f - w) / ((f - n) w)   near→1, far→0
/// u24/u16 then quantize d to round(d · (2^N - 1)) / (2^N - 1).
enum class DepthFormat { kF32Reversed, kF32, kU24, kU16 };

std::string_view ToString(DepthFormat format);
/// Parses "f32-reversed", "f32", "u24", "u16"; nullopt otherwise.
std::optional<DepthFormat> ParseDepthFormat(std::string_view text);

/// Unquantized window depth of view depth w (double precision).
double WindowDepth(DepthFormat format, double near, double far, double w);
/// The stored value of window depth d: float for f32 formats, the quantized
/// level divided by (2^N - 1) for integer formats.
float StoreDepth(DepthFormat format, double d);
/// True when stored depth a is strictly in front of stored depth b
/// (a < b for standard formats, a > b for reversed).
bool DepthCloser(DepthFormat format, float a, float b);
/// The clear value: the far plane in this format (1 standard, 0 reversed).
float ClearDepth(DepthFormat format);
/// The format's resolution at window depth d: one quantum for integer
/// formats, the float spacing at d for f32 formats.
double DepthResolution(DepthFormat format, double d);

// ---------------------------------------------------------------------------
// Samples and the visibility buffer
// ---------------------------------------------------------------------------

/// Sample positions within a pixel, as offsets in [0,1)² from the pixel's
/// top-left corner (screen y points down). Offsets are multiples of 1/16 so
/// that they are exact on every sub-pixel grid of 4 or more bits.
struct SamplePattern {
  std::vector<glm::dvec2> offsets;
  int count() const { return static_cast<int>(offsets.size()); }
  /// One sample at the pixel centre (0.5, 0.5).
  static SamplePattern Center();
  /// The standard multisample positions of Direct3D 10.1+ for 1, 2, 4, 8 or
  /// 16 samples (1 is Center()), and tessera's lattice patterns of 32 and 64
  /// samples for A-buffer coverage masks (docs/abuffer.md: 2 resp. 4 samples
  /// in every row and column of the 16×16 grid); nullopt for any other count.
  /// Every offset is a multiple of 1/16, as the struct requires.
  static std::optional<SamplePattern> Standard(int count);
};

/// Mesh/primitive id of a sample no surface covers.
inline constexpr std::uint32_t kNoHit = 0xFFFFFFFFu;

/// std::allocator, except that resize() leaves new elements uninitialized
/// (default-initialization), so that growing a per-sample array neither
/// writes it nor touches its pages: an engine that writes every sample itself
/// (the tiled engine clears each tile while the tile is in cache) then pays
/// the first touch once, in parallel, instead of a serial memset before it.
/// Arrays of at least this many bytes are allocated on 2 MiB boundaries and
/// in whole 2 MiB pages, advised as transparent huge pages (Linux): a fresh
/// frame's first touch then faults 512 times less (docs/performance.md).
inline constexpr std::size_t kHugePageBytes = std::size_t{2} << 20;
void* AllocateHugePages(std::size_t bytes);
void FreeHugePages(void* data, std::size_t bytes) noexcept;

template <typename T>
struct SampleAllocator {
  using value_type = T;
  SampleAllocator() = default;
  template <typename U>
  SampleAllocator(const SampleAllocator<U>&) noexcept {}  // NOLINT: rebinding is implicit
  T* allocate(std::size_t n) {
    if (n * sizeof(T) < kHugePageBytes) return std::allocator<T>().allocate(n);
    return static_cast<T*>(AllocateHugePages(n * sizeof(T)));
  }
  void deallocate(T* p, std::size_t n) noexcept {
    if (n * sizeof(T) < kHugePageBytes) return std::allocator<T>().deallocate(p, n);
    FreeHugePages(p, n * sizeof(T));
  }
  template <typename U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  friend bool operator==(const SampleAllocator&, const SampleAllocator&) { return true; }
};

/// One per-sample array of a VisibilityBuffer.
template <typename T>
using SampleArray = std::vector<T, SampleAllocator<T>>;

/// Per-sample visibility: what surface is seen at each sample, as SoA arrays
/// indexed by Index(x, y, s). mesh_id is the index of the scene's mesh entry
/// (instance), prim_id the triangle within that mesh's index buffer, b1/b2
/// the perspective-correct barycentrics of vertices 1 and 2 of that triangle.
struct VisibilityBuffer {
  int width = 0;
  int height = 0;
  SamplePattern pattern;
  DepthFormat depth_format = DepthFormat::kF32Reversed;
  SampleArray<float> depth;
  SampleArray<std::uint32_t> mesh_id;
  SampleArray<std::uint32_t> prim_id;
  /// Stored barycentrics (perspective-correct b1, b2 of the original
  /// triangle), or empty: the z-buffer engines store none, and shading
  /// derives them on demand from the ids and the sample's position
  /// (scene::RayBarycentrics, the one definition). Producers that have them
  /// anyway (the ray caster, the object-space methods, the A-buffer's
  /// opaque pass) store them.
  SampleArray<float> b1;
  SampleArray<float> b2;

  /// Sizes every array for width × height × pattern samples (b1, b2 only
  /// when `with_barycentrics`, else empty) and clears them (depth to
  /// ClearDepth(format), ids to kNoHit, barycentrics to 0).
  void Reset(int width, int height, const SamplePattern& pattern, DepthFormat format,
             bool with_barycentrics = true);
  /// Sizes every array as Reset does but leaves the samples' values
  /// unspecified (neither written nor, where the arrays grow, touched): for
  /// an engine that writes every sample itself. Keeps the arrays' storage
  /// when it is large enough, as Reset does.
  void Resize(int width, int height, const SamplePattern& pattern, DepthFormat format,
              bool with_barycentrics = true);
  bool has_barycentrics() const { return !b1.empty(); }
  std::size_t num_samples() const { return depth.size(); }
  std::size_t Index(int x, int y, int s) const {
    return (static_cast<std::size_t>(y) * width + x) * pattern.offsets.size() + s;
  }
  /// Screen position of sample s of pixel (x, y), in pixels.
  glm::dvec2 SamplePosition(int x, int y, int s) const {
    return glm::dvec2(x, y) + pattern.offsets[s];
  }
};

/// Most coverage bits a fragment holds (its mask is one 64-bit word).
inline constexpr int kMaxFragmentSamples = 64;

/// One A-buffer fragment (Carpenter 1984): a surface's part of one pixel.
/// Kept as one record (AoS) because insertion and merging move whole
/// fragments. Depths are stored values of the buffer's format.
struct Fragment {
  float depth = 0.0f;          ///< nearest covered sample: the sort key
  float depth_far = 0.0f;      ///< farthest covered sample
  std::uint32_t mesh_id = kNoHit;
  std::uint32_t prim_id = kNoHit;
  std::uint64_t coverage = 0;  ///< bit s: pattern sample s is covered and visible
  float alpha = 1.0f;          ///< material opacity (1: opaque)
  float b1 = 0.0f, b2 = 0.0f;  ///< perspective-correct barycentrics at the lowest set bit
  /// 1: the fragment stands for two surfaces or more that an overflowing
  /// list merged (its ids are the nearer's); in the record's padding.
  std::uint32_t merged = 0;
};
static_assert(sizeof(Fragment) == 40, "a fragment is 40 bytes");

/// Per-pixel fragment lists of an A-buffer frame, CSR style: pixel p's
/// fragments are fragments[first[p] .. first[p + 1]), front to back (by
/// depth, ties by mesh id, then primitive id). approximated[p] is 1 when the
/// pixel's list overflowed its budget and deeper fragments were merged.
///
/// A sample composites the fragments that cover it in list order, except in
/// a crossing pixel: one where two fragments covering a common sample have
/// overlapping depth intervals [depth_far, depth], so that the list's order
/// need not be the sample's. Those pixels (ascending in crossing_pixels;
/// none under ABufferOrder::kZmin) keep every fragment's depth at every
/// sample, crossing_depth[crossing_first[k] + j·samples + s] for fragment j
/// of the list of pixel crossing_pixels[k] (a value of no meaning where j
/// does not cover s), and a sample composites its fragments in its own
/// depth order, ties by mesh id, then primitive id (SampleOrder).
struct FragmentBuffer {
  int width = 0;
  int height = 0;
  SamplePattern pattern;  ///< coverage bit s is pattern.offsets[s]
  DepthFormat depth_format = DepthFormat::kF32Reversed;
  std::vector<std::uint32_t> first;  ///< width × height + 1 offsets
  std::vector<Fragment> fragments;
  std::vector<std::uint8_t> approximated;  ///< per pixel
  std::vector<std::uint32_t> crossing_pixels;
  std::vector<std::uint32_t> crossing_first;  ///< crossing_pixels.size() + 1 offsets, or empty
  std::vector<float> crossing_depth;

  std::size_t num_pixels() const { return static_cast<std::size_t>(width) * height; }
  /// The index k of pixel p in crossing_pixels, or -1 if p is not crossing.
  std::ptrdiff_t CrossingIndex(std::size_t p) const;
  /// Appends to `out` (cleared first) the indices into `fragments` of the
  /// fragments covering sample s of pixel p, in the order the sample
  /// composites them: every one that covers it (a consumer stops at the
  /// first opaque one).
  void SampleOrder(std::size_t p, int s, std::vector<std::uint32_t>& out) const;
  /// What is wrong with the crossing pixels' arrays (empty: nothing), for
  /// a buffer whose first and fragments are well formed: the pixels
  /// ascending and in range, one depth per fragment and sample of each, no
  /// NaN among them.
  std::string CrossingProblem() const;
  std::size_t PixelIndex(int x, int y) const { return static_cast<std::size_t>(y) * width + x; }
  /// The mask with every pattern sample set.
  std::uint64_t FullMask() const {
    return pattern.count() >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << pattern.count()) - 1;
  }
};

/// A linear-light RGBA image, one value per pixel (samples already resolved),
/// rows top to bottom.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<glm::vec4> pixels;
  glm::vec4& at(int x, int y) { return pixels[static_cast<std::size_t>(y) * width + x]; }
  const glm::vec4& at(int x, int y) const {
    return pixels[static_cast<std::size_t>(y) * width + x];
  }
};

// ---------------------------------------------------------------------------
// Options and stats
// ---------------------------------------------------------------------------

/// Cull reasons, combined as a bit set.
enum CullFlags : std::uint32_t {
  kCullNone = 0,
  kCullFrustum = 1u << 0,
  kCullBackface = 1u << 1,
  kCullSmall = 1u << 2,
  kCullOcclusion = 1u << 3,
};
/// Parses "none" or a comma-separated subset of frustum,backface,small,occlusion.
std::optional<std::uint32_t> ParseCull(std::string_view text);
std::string CullToString(std::uint32_t cull);

/// Which winding is a front face, seen in normalized device coordinates
/// (y up), as OpenGL's glFrontFace.
enum class FrontFace { kCcw, kCw };

/// Which rasterizer runs: the scalar reference (the oracle) or the parallel
/// tiled SIMD engine, which must produce exactly the same VisibilityBuffer.
enum class Engine { kReference, kTiled };
std::string_view ToString(Engine engine);
std::optional<Engine> ParseEngine(std::string_view text);

/// The SIMD instruction set a renderer's kernels run: kAuto is the widest
/// this CPU and build have; kScalar is the portable lane emulation.
enum class Isa { kAuto, kScalar, kSse4, kAvx2, kAvx512 };
/// The order in which an A-buffer sample composites its surfaces: kExact,
/// each sample's own depth order wherever a pixel's fragments overlap in
/// depth; kZmin, Carpenter's order of one depth per fragment (its nearest),
/// an approximation where surfaces cross inside a pixel (docs/abuffer.md).
enum class ABufferOrder { kExact, kZmin };
std::string_view ToString(ABufferOrder order);
/// Parses exact, zmin.
std::optional<ABufferOrder> ParseABufferOrder(std::string_view text);

/// "auto", "scalar", "sse4", "avx2", "avx512": the names options take and
/// stats report.
std::string_view ToString(Isa isa);
/// Parses those names.
std::optional<Isa> ParseIsa(std::string_view text);

/// How depth is evaluated at a sample (DESIGN's precision contracts,
/// docs/verification.md): kExact evaluates the triangle's depth plane in
/// double and rounds once to the stored format (the oracle); kFast rounds the
/// plane at the snapped vertices to fp32 once per triangle and interpolates
/// in fp32 from the exact integer edge values. Coverage and order are the
/// same in both.
enum class Precision { kFast, kExact };
std::string_view ToString(Precision precision);
/// Parses fast, exact.
std::optional<Precision> ParsePrecision(std::string_view text);

/// Which visibility method computes the frame: the image-space z-buffer
/// (raster/), the A-buffer (raster/, per-pixel fragment lists), or one of the
/// lecture's object-space methods (visibility/).
enum class Method { kZBuffer, kABuffer, kPainter, kBsp, kWarnock, kHiddenLine };
std::string_view ToString(Method method);
/// Parses zbuffer, abuffer, painter, bsp, warnock, hidden-line.
std::optional<Method> ParseMethod(std::string_view text);

/// The A-buffer's fragments per pixel when nothing else says (the command
/// line, the scene file and RenderOptions alike): 32 leave no pixel of
/// `glass` at 16 samples overflowing (8: 225 726 pixels, 16: 3 417;
/// docs/abuffer.md), and the tile pool is per-thread scratch (33 × 4096 ×
/// 40 B ≈ 5.4 MB per thread at 64 px tiles), touched only where fragments are.
inline constexpr int kDefaultABufferBudget = 32;

/// Every knob of a frame. Each is reported in stats.
struct RenderOptions {
  Engine engine = Engine::kTiled;
  Isa isa = Isa::kAuto;  ///< SIMD target
  DepthFormat depth = DepthFormat::kF32Reversed;
  Precision precision = Precision::kFast;  ///< depth contract (ContractOf)
  int subpixel_bits = 8;                   ///< 4, 8, 12 or 16
  /// CullFlags: by default the two that never change the image
  std::uint32_t cull = kCullFrustum | kCullSmall;
  FrontFace front_face = FrontFace::kCcw;
  int threads = 0;                         ///< 0: all hardware threads
  int tile_px = 128;  ///< the fastest of 16..128 on every canonical workload (docs/performance.md)
  bool robust_truth = true;                ///< Embree's robust scene flag
  Method method = Method::kZBuffer;
  int samples = 1;                         ///< samples per pixel (SamplePattern::Standard)
  bool depth_test = true;                  ///< false: later triangles always overwrite
  /// The tiled z-buffer's per-block hierarchical depth (never changes the
  /// frame; off only to measure or test it).
  bool hierarchical_depth = true;
  int abuffer_budget = kDefaultABufferBudget;  ///< A-buffer pool: fragments per pixel of a tile
  ABufferOrder abuffer_order = ABufferOrder::kExact;  ///< how an A-buffer sample composites

  friend bool operator==(const RenderOptions&, const RenderOptions&) = default;
};

/// The contract a frame of these options evaluates its depths by:
/// options.precision for the z-buffer and the object-space methods that
/// paint its snapped triangles (painter, bsp, warnock); exact for the
/// A-buffer and hidden-line, which have no fast path.
Precision ContractOf(const RenderOptions& options);

/// What a stage measured: timings in milliseconds and counters, both keyed by
/// dotted names ("triangles.culled.backface") that become nested JSON objects;
/// info holds strings ("isa", "depth"). Maps keep the output order stable.
struct Stats {
  std::map<std::string, double> timings_ms;
  std::map<std::string, std::int64_t> counts;
  std::map<std::string, std::string> info;

  void Add(const std::string& key, std::int64_t n) { counts[key] += n; }
  void Merge(const Stats& other);
};

/// Times the enclosing scope into stats.timings_ms[key] (accumulating).
class ScopedTimer {
 public:
  ScopedTimer(Stats& stats, std::string key);
  ~ScopedTimer();
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  Stats& stats_;
  std::string key_;
  std::int64_t start_ns_;
};

/// Number of worker threads for a requested count (0 → hardware threads).
int ResolveThreads(int requested);

// ---------------------------------------------------------------------------
// Progress and memory (src/core/progress.cpp)
// ---------------------------------------------------------------------------

/// stderr when it is a terminal (isatty), else nullptr: where progress goes.
std::FILE* TerminalStderr();

/// A one-line progress bar for long operations (loading or writing large
/// meshes). It draws on `terminal` (nullptr: nothing, as when stderr is a
/// pipe or a log), not before `delay_ms` has passed (quick operations never
/// draw) and at most every 100 ms (10 redraws a second are smooth to the eye
/// and cost nothing next to gigabytes of parsing). Call Update from one thread.
class Progress {
 public:
  Progress(std::string label, std::uint64_t total, std::FILE* terminal = TerminalStderr(),
           int delay_ms = 500);
  /// Draws the final state and ends the line, if anything was drawn.
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  /// `done` of `total` units are complete (clamped to total).
  void Update(std::uint64_t done);
  /// Number of times the bar was drawn so far.
  int redraws() const { return redraws_; }

 private:
  void Draw(std::int64_t now_ns);

  std::string label_;
  std::uint64_t total_;
  std::uint64_t done_ = 0;
  std::FILE* terminal_;
  std::int64_t start_ns_;
  std::int64_t delay_ns_;
  std::int64_t last_draw_ns_ = 0;
  int redraws_ = 0;
};

/// Peak resident set size of this process in bytes (VmHWM of
/// /proc/self/status, else getrusage's ru_maxrss), or -1 if unknown.
std::int64_t PeakRssBytes();
/// Current resident set size in bytes (VmRSS), or -1 if unknown.
std::int64_t CurrentRssBytes();
/// Resets the peak to the current RSS (Linux: "5" to /proc/self/clear_refs),
/// so that PeakRssBytes measures one phase; false if the system cannot.
bool ResetPeakRss();

// ---------------------------------------------------------------------------
// Files
// ---------------------------------------------------------------------------

/// Writes a file so that readers never see a partial one: `write` fills a
/// temporary file beside `path`, which is renamed over `path` only when
/// `write` returns normally. On any failure the temporary is removed and an
/// Error naming `path` is thrown.
void WriteFileAtomically(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path& tmp)>& write);

}  // namespace tessera
