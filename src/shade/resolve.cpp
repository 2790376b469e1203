// The A-buffer resolve (shade.h ResolveFragments), bit for bit the image of
// its plain oracle (detail/resolve_reference.cpp) at a fraction of the work.
// Per pixel, samples that the same fragments cover composite the same "over",
// so the samples are split into such classes as the fragments go by and each
// class is composited once; each fragment is shaded where it is first needed
// (no visibility buffer, no per-fragment colour array); the samples are then
// summed in sample order, as the oracle sums them, unless the sum is exact.
#include <tbb/blocked_range2d.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <functional>
#include <string>

#include "shade/detail/resolve.h"
#include "shade/detail/shader.h"

namespace tessera::shade {
namespace {

constexpr std::string_view kWhere = "resolve";
/// Tiles of the resolve: 32×32 pixels, as in Shade, keep the triangles a
/// tile shows in the shader's triangle cache.
constexpr int kTilePx = 32;

/// Fragment `index` of `pixel` as SurfaceShader reads it.
class FragmentPoint {
 public:
  FragmentPoint(const FragmentBuffer& buffer, std::size_t pixel, std::uint32_t index)
      : buffer_(buffer), pixel_(pixel), index_(index) {}
  std::uint32_t mesh_id() const { return buffer_.fragments[index_].mesh_id; }
  std::uint32_t prim_id() const { return buffer_.fragments[index_].prim_id; }
  float b1() const { return buffer_.fragments[index_].b1; }
  float b2() const { return buffer_.fragments[index_].b2; }
  std::string Name() const {
    return "fragment " + std::to_string(index_ - buffer_.first[pixel_]) + " of pixel (" +
           std::to_string(pixel_ % buffer_.width) + ", " + std::to_string(pixel_ / buffer_.width) +
           ")";
  }

 private:
  const FragmentBuffer& buffer_;
  std::size_t pixel_;
  std::uint32_t index_;
};

/// v rounded to float, back in double. GCC 12 at -O3 drops this rounding
/// when its SLP vectorizer pairs two such conversions with their widening
/// back (the oracle test catches it), so CMakeLists.txt compiles this file
/// without that pass.
glm::dvec3 RoundToFloat(const glm::dvec3& v) { return glm::dvec3(glm::vec3(v)); }

/// The samples of a pixel that the same fragments have covered so far, and
/// their composite: colour (r, g, b) and transmittance t of "over". `fresh`:
/// no fragment yet (the value is 0); `exact`: the value is a float, because
/// it is 0 or the colour of one opaque fragment (C = 0 + 1·1·c, T = 0).
struct SampleClass {
  std::uint64_t mask;
  double r, g, b, t;
  bool fresh, exact;
};

/// Biased binary exponent of a double (0x7FF: infinite or NaN).
int ExponentField(double x) {
  return static_cast<int>(std::bit_cast<std::uint64_t>(x) >> 52) & 0x7FF;
}

/// True when sums of up to 64 of these float values (finite, any mix) are
/// exact in double in any order. Every float x is a multiple of 2^(e − 23),
/// e its exponent, so every partial sum is a multiple of U = 2^(e_min − 23)
/// and below 64·2^(e_max + 1) in magnitude; a double holds every multiple of
/// U below 2^53·U, which e_max − e_min ≤ 23 guarantees. Zeros add nothing.
bool SumsExactly(const double* values, int count, int stride) {
  int low = 0x7FF, high = 0;
  for (int k = 0; k < count; ++k) {
    const double x = values[k * stride];
    if (x == 0.0) continue;
    const int e = ExponentField(x);
    low = std::min(low, e);
    high = std::max(high, e);
  }
  return high < 0x7FF && high - low <= 23;
}

/// Resolves pixels, one at a time, on one thread.
class PixelResolver {
 public:
  PixelResolver(const FragmentBuffer& buffer, const detail::ShadingFrame& frame)
      : buffer_(buffer), shader_(frame), needs_barycentrics_(
                                             detail::NeedsBarycentrics(frame.shading)) {}

  /// `crossing`: the pixel is one of the buffer's crossing pixels.
  glm::vec4 Resolve(std::size_t pixel, bool crossing) {
    const std::uint32_t begin = buffer_.first[pixel], end = buffer_.first[pixel + 1];
    if (begin == end) return glm::vec4(0.0f);  // the oracle's sum of zeros
    glm::vec4 colour;
    const bool opaque = Validate(pixel, begin, end);
    if (crossing) return Average(CompositeBySample(pixel));
    if (opaque && ResolveOpaque(pixel, begin, end, colour)) return colour;
    const int count = Composite(pixel, begin, end);
    return Average(count);
  }

 private:
  /// Every fragment of the pixel, visible or not, is checked as the oracle
  /// checks them all: alpha in [0, 1], ids the scene has, finite
  /// barycentrics where the model reads them.
  /// Returns whether every fragment is opaque.
  bool Validate(std::size_t pixel, std::uint32_t begin, std::uint32_t end) const {
    bool opaque = true;
    for (std::uint32_t i = begin; i < end; ++i) {
      const float a = buffer_.fragments[i].alpha;
      opaque = opaque && a == 1.0f;
      const FragmentPoint point(buffer_, pixel, i);
      if (!(a >= 0.0f && a <= 1.0f)) {
        Fail(kWhere, point.Name() + " has alpha " + std::to_string(a) + " outside [0, 1]");
      }
      shader_.CheckIds(point);
      if (needs_barycentrics_) detail::SurfaceShader::StoredBarycentrics(point);
    }
    return opaque;
  }

  /// A pixel of opaque fragments: a sample shows the first fragment that
  /// covers it (C = 0 + 1·1·c, T = 0) or nothing (0, T = 1), so fragment i
  /// shows on the samples it covers that no earlier one did. Those values
  /// are floats; when their sums are exact (SumsExactly), Σ samples·colour
  /// is the oracle's sum, and `colour` is the pixel. Returns false, having
  /// set nothing, when the sums may round.
  bool ResolveOpaque(std::size_t pixel, std::uint32_t begin, std::uint32_t end,
                     glm::vec4& colour) {
    const int n = buffer_.pattern.count();
    std::uint64_t open = buffer_.FullMask();
    glm::dvec3 sum(0.0);
    int low = 0x7FF, high = 0;  // exponent fields of the nonzero components
    for (std::uint32_t i = begin; i < end && open != 0; ++i) {
      const std::uint64_t shown = buffer_.fragments[i].coverage & open;
      if (shown == 0) continue;
      open &= ~shown;
      const glm::dvec3 c = Colour(pixel, i);
      for (int k = 0; k < 3; ++k) {
        if (c[k] == 0.0) continue;
        low = std::min(low, ExponentField(c[k]));
        high = std::max(high, ExponentField(c[k]));
      }
      sum += static_cast<double>(std::popcount(shown)) * c;
    }
    if (high == 0x7FF || high - low > 23) return false;
    const double covered = n - std::popcount(open);
    colour = glm::vec4(glm::dvec4(sum, covered) / static_cast<double>(n));
    return true;
  }

  /// Front-to-back "over" (Porter and Duff 1984) per class of samples:
  /// C += T·α·c, T *= 1 − α, a class ending when T reaches 0, in exactly
  /// the oracle's operations per sample. A fragment that covers part of a
  /// class splits it first. Returns the number of classes (≤ samples).
  int Composite(std::size_t pixel, std::uint32_t begin, std::uint32_t end) {
    classes_[0] = {buffer_.FullMask(), 0.0, 0.0, 0.0, 1.0, true, true};
    int count = 1;
    std::uint64_t live = 1;               // bit k: class k still transmits
    std::uint64_t open = classes_[0].mask;  // the samples of the live classes
    for (std::uint32_t i = begin; i < end && open != 0; ++i) {
      const Fragment& f = buffer_.fragments[i];
      const std::uint64_t covered = f.coverage & open;
      if (covered == 0) continue;
      const glm::dvec3 c = Colour(pixel, i);
      const double a = f.alpha, keep = 1.0 - a;
      for (std::uint64_t bits = live; bits != 0; bits &= bits - 1) {
        const int k = std::countr_zero(bits);
        SampleClass& s = classes_[k];
        const std::uint64_t inside = s.mask & covered;
        if (inside == 0) continue;
        if (inside != s.mask) {
          classes_[count] = s;
          classes_[count].mask = s.mask & ~inside;
          live |= std::uint64_t{1} << count;
          ++count;
          s.mask = inside;
        }
        const double w = s.t * a;
        s.r += w * c.r;
        s.g += w * c.g;
        s.b += w * c.b;
        s.t *= keep;
        s.exact = s.fresh && a == 1.0;
        s.fresh = false;
        if (!(s.t > 0.0)) {
          live &= ~(std::uint64_t{1} << k);
          open &= ~s.mask;
        }
      }
    }
    return count;
  }

  /// Composite for a crossing pixel, whose samples composite their
  /// fragments each in its own order (FragmentBuffer::SampleOrder): a class
  /// per sample, the same operations. Returns the number of classes.
  int CompositeBySample(std::size_t pixel) {
    const int n = buffer_.pattern.count();
    for (int k = 0; k < n; ++k) {
      SampleClass& s = classes_[k];
      s = {std::uint64_t{1} << k, 0.0, 0.0, 0.0, 1.0, true, true};
      buffer_.SampleOrder(pixel, k, order_);
      for (std::size_t j = 0; j < order_.size() && s.t > 0.0; ++j) {
        const glm::dvec3 c = Colour(pixel, order_[j]);
        const double a = buffer_.fragments[order_[j]].alpha;
        const double w = s.t * a;
        s.r += w * c.r;
        s.g += w * c.g;
        s.b += w * c.b;
        s.t *= 1.0 - a;
        s.exact = s.fresh && a == 1.0;
        s.fresh = false;
      }
    }
    return n;
  }

  /// The fragment's colour as the oracle has it: Shade's box filter of one
  /// sample, (0 + c) / 1 in double, stored as a float.
  glm::dvec3 Colour(std::size_t pixel, std::uint32_t index) {
    const glm::dvec3 c = shader_.Color(FragmentPoint(buffer_, pixel, index));
    return RoundToFloat(glm::dvec3(0.0) + c);
  }

  /// The box filter over the samples: the mean of (C, 1 − T) summed in
  /// sample order, as the oracle sums it, or, when every class's value is a
  /// float and their sums are exact (SumsExactly), as Σ samples·value over
  /// the classes: the same double in fewer additions.
  glm::vec4 Average(int count) const {
    const int n = buffer_.pattern.count();
    bool exact = true;
    for (int k = 0; k < count; ++k) exact = exact && classes_[k].exact;
    constexpr int kStride = sizeof(SampleClass) / sizeof(double);
    static_assert(sizeof(SampleClass) % sizeof(double) == 0);
    if (exact && SumsExactly(&classes_[0].r, count, kStride) &&
        SumsExactly(&classes_[0].g, count, kStride) &&
        SumsExactly(&classes_[0].b, count, kStride)) {
      glm::dvec4 sum(0.0);
      for (int k = 0; k < count; ++k) {
        const SampleClass& s = classes_[k];
        const double samples = std::popcount(s.mask);
        sum += samples * glm::dvec4(s.r, s.g, s.b, 1.0 - s.t);
      }
      return glm::vec4(sum / static_cast<double>(n));
    }
    glm::dvec4 sum(0.0);
    if (count == 1) {  // every sample alike (the oracle's n additions of one value)
      const glm::dvec4 v(classes_[0].r, classes_[0].g, classes_[0].b, 1.0 - classes_[0].t);
      for (int i = 0; i < n; ++i) sum += v;
      return glm::vec4(sum / static_cast<double>(n));
    }
    glm::dvec4 sample[kMaxFragmentSamples];  // each sample's value, in sample order
    for (int k = 0; k < count; ++k) {
      const SampleClass& s = classes_[k];
      const glm::dvec4 v(s.r, s.g, s.b, 1.0 - s.t);
      for (std::uint64_t bits = s.mask; bits != 0; bits &= bits - 1) {
        sample[std::countr_zero(bits)] = v;
      }
    }
    for (int i = 0; i < n; ++i) sum += sample[i];
    return glm::vec4(sum / static_cast<double>(n));
  }

  const FragmentBuffer& buffer_;
  detail::SurfaceShader shader_;
  bool needs_barycentrics_;
  SampleClass classes_[kMaxFragmentSamples];
  std::vector<std::uint32_t> order_;  // a sample's fragments (CompositeBySample)
};

void ResolveTile(const FragmentBuffer& buffer, PixelResolver& resolver,
                 const tbb::blocked_range2d<int>& tile, Image& image) {
  const std::vector<std::uint32_t>& crossing = buffer.crossing_pixels;
  for (int y = tile.rows().begin(); y < tile.rows().end(); ++y) {
    // The row's crossing pixels, met in order.
    auto next = std::lower_bound(crossing.begin(), crossing.end(),
                                 buffer.PixelIndex(tile.cols().begin(), y));
    for (int x = tile.cols().begin(); x < tile.cols().end(); ++x) {
      const std::size_t p = buffer.PixelIndex(x, y);
      const bool is_crossing = next != crossing.end() && *next == p;
      next += is_crossing ? 1 : 0;
      image.pixels[p] = resolver.Resolve(p, is_crossing);
    }
  }
}

void ResolveFrame(const FragmentBuffer& buffer, const detail::ShadingFrame& frame, int threads,
                  Image& image) {
  const tbb::blocked_range2d<int> all(0, buffer.height, kTilePx, 0, buffer.width, kTilePx);
  if (threads == 1) {
    PixelResolver resolver(buffer, frame);
    ResolveTile(buffer, resolver, all, image);
    return;
  }
  // By reference: enumerable_thread_specific keeps copies of its arguments.
  tbb::enumerable_thread_specific<PixelResolver> resolvers(std::cref(buffer), std::cref(frame));
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(
        all,
        [&](const tbb::blocked_range2d<int>& tile) {
          ResolveTile(buffer, resolvers.local(), tile, image);
        },
        tbb::simple_partitioner());
  });
}

}  // namespace

namespace detail {

void ValidateFragmentLayout(const FragmentBuffer& b) {
  const int n = b.pattern.count();
  if (b.width < 0 || b.height < 0 || n < 1 || n > kMaxFragmentSamples) {
    Fail(kWhere, "fragment buffer of " + std::to_string(b.width) + "x" + std::to_string(b.height) +
                     " pixels with " + std::to_string(n) +
                     " coverage samples cannot be resolved (1..64 samples)");
  }
  const std::size_t pixels = b.num_pixels();
  if (b.first.size() != pixels + 1 || b.first.front() != 0 ||
      b.first.back() != b.fragments.size()) {
    Fail(kWhere, "fragment buffer offsets do not describe " + std::to_string(b.fragments.size()) +
                     " fragments of " + std::to_string(pixels) + " pixels");
  }
  for (std::size_t p = 0; p < pixels; ++p) {
    if (b.first[p] > b.first[p + 1]) {
      Fail(kWhere, "fragment list of pixel " + std::to_string(p) + " ends before it begins");
    }
  }
  if (const std::string problem = b.CrossingProblem(); !problem.empty()) Fail(kWhere, problem);
}

}  // namespace detail

Image ResolveFragments(const FragmentBuffer& buffer, const scene::Scene& scene,
                       const ShadeOptions& options) {
  if (options.threads < 0) Fail(kWhere, "threads must be 0 (all) or positive");
  detail::ValidateFragmentLayout(buffer);
  Image image{buffer.width, buffer.height, {}};
  image.pixels.resize(buffer.num_pixels());
  if (buffer.fragments.empty()) return image;  // nothing to shade: transparent black
  const detail::ShadingFrame frame = detail::MakeShadingFrame(scene, options);
  const int threads = ResolveThreads(options.threads);
  try {
    ResolveFrame(buffer, frame, threads, image);
  } catch (const Error&) {
    // Tiles fail in any order; one thread resolves the pixels in buffer
    // order, so the Error is the one of the first bad fragment.
    if (threads == 1) throw;
    ResolveFrame(buffer, frame, 1, image);
  }
  return image;
}

}  // namespace tessera::shade
