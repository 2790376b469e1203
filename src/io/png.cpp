// PNG output: a premultiplied linear image becomes straight-alpha 8-bit sRGB
// RGBA through libpng, written into WriteFileAtomically's temporary. libpng's
// errors come back as tessera::Error naming the target file.
#include <png.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <system_error>
#include <vector>

#include "io/io.h"

namespace tessera::io {
namespace {

/// The sRGB transfer function of IEC 61966-2-1 (linear → encoded), in double
/// so that the 8-bit rounding below sees the exact curve.
double EncodeSrgb(double linear) {
  if (linear <= 0.0031308) return 12.92 * linear;
  return 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
}

/// Clamps to [0,1] (NaN → 0): the domain of both transfer functions.
double Clamp01(double v) {
  if (!(v > 0.0)) return 0.0;
  return v < 1.0 ? v : 1.0;
}

/// Nearest of 256 levels for an encoded value in [0,1]; halves round up.
std::uint8_t Quantize8(double encoded) {
  return static_cast<std::uint8_t>(std::floor(encoded * 255.0 + 0.5));
}

/// One pixel: premultiplied linear RGBA → straight 8-bit sRGB RGBA.
void EncodePixel(const glm::vec4& p, std::uint8_t* out) {
  const double alpha = Clamp01(p.a);
  out[3] = Quantize8(alpha);
  for (int c = 0; c < 3; ++c) {
    const double straight = alpha > 0.0 ? static_cast<double>(p[c]) / alpha : 0.0;
    out[c] = Quantize8(EncodeSrgb(Clamp01(straight)));
  }
}

// libpng reports errors through a callback that must not return: libpng
// would print and longjmp itself. A C++ exception must not unwind through
// libpng's C frames either, so the callback records the message and
// longjmps back to RunLibpng, whose frame holds only trivially destructible
// objects (longjmp skips destructors, which is then harmless).
struct PngErrorState {
  char message[256] = {};
  char warning[256] = {};
};

void OnPngError(png_structp png, png_const_charp message) {
  auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
  std::snprintf(state->message, sizeof state->message, "%s", message);
  png_longjmp(png, 1);
}

void OnPngWarning(png_structp png, png_const_charp message) {
  auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
  std::snprintf(state->warning, sizeof state->warning, "%s", message);
}

struct PngRun {
  std::FILE* file;
  png_structp png;
  png_infop info;
  png_bytepp rows;
  png_uint_32 width;
  png_uint_32 height;
};

/// Every libpng call that can fail, under one setjmp. Returns false after a
/// libpng error (the message is in the error state).
bool RunLibpng(const PngRun& run) {
  if (setjmp(png_jmpbuf(run.png))) return false;
  png_init_io(run.png, run.file);
  png_set_IHDR(run.png, run.info, run.width, run.height, 8, PNG_COLOR_TYPE_RGB_ALPHA,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  // Declares the encoding (sRGB plus the matching gAMA/cHRM for older
  // readers). No tIME chunk is ever written, so the bytes are deterministic.
  png_set_sRGB_gAMA_and_cHRM(run.png, run.info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_write_info(run.png, run.info);
  png_write_image(run.png, run.rows);
  png_write_end(run.png, run.info);
  return true;
}

/// Owns the libpng structures; destroyed on every path out of WriteEncoded.
class PngWriter {
 public:
  explicit PngWriter(PngErrorState* state)
      : png_(png_create_write_struct(PNG_LIBPNG_VER_STRING, state, OnPngError, OnPngWarning)) {
    if (png_ != nullptr) info_ = png_create_info_struct(png_);
  }
  ~PngWriter() { png_destroy_write_struct(&png_, &info_); }
  PngWriter(const PngWriter&) = delete;
  PngWriter& operator=(const PngWriter&) = delete;
  png_structp png() const { return png_; }
  png_infop info() const { return info_; }

 private:
  png_structp png_ = nullptr;
  png_infop info_ = nullptr;
};

/// Closes the file unless Close() already did (exception paths).
class FileCloser {
 public:
  explicit FileCloser(std::FILE* file) : file_(file) {}
  ~FileCloser() {
    if (file_ != nullptr) std::fclose(file_);
  }
  FileCloser(const FileCloser&) = delete;
  FileCloser& operator=(const FileCloser&) = delete;
  /// True when everything buffered reached the file.
  bool Close() {
    const bool ok = std::ferror(file_) == 0 && std::fclose(file_) == 0;
    file_ = nullptr;
    return ok;
  }

 private:
  std::FILE* file_;
};

void WriteEncoded(const std::filesystem::path& tmp, const std::string& where,
                  std::vector<std::uint8_t>& bytes, int width, int height) {
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  const std::size_t row_bytes = static_cast<std::size_t>(width) * 4;
  for (int y = 0; y < height; ++y) rows[y] = bytes.data() + y * row_bytes;

  std::FILE* file = std::fopen(tmp.c_str(), "wb");
  if (file == nullptr) {
    Fail(where, "cannot open for writing: " +
                    std::error_code(errno, std::generic_category()).message());
  }
  FileCloser closer(file);
  PngErrorState state;
  PngWriter writer(&state);
  if (writer.png() == nullptr || writer.info() == nullptr) {
    Fail(where, "cannot write PNG: libpng could not allocate its state");
  }
  const PngRun run{file, writer.png(), writer.info(), rows.data(),
                   static_cast<png_uint_32>(width), static_cast<png_uint_32>(height)};
  if (!RunLibpng(run)) {
    std::string message = "cannot write PNG: " + std::string(state.message);
    if (state.warning[0] != '\0') message += " (" + std::string(state.warning) + ")";
    Fail(where, message);
  }
  if (!closer.Close()) Fail(where, "cannot write PNG: the file could not be written completely");
}

}  // namespace

void WritePng(const std::filesystem::path& path, const Image& image) {
  const std::string where = path.string();
  if (image.width <= 0 || image.height <= 0) {
    Fail(where, "cannot write a PNG of " + std::to_string(image.width) + "x" +
                    std::to_string(image.height) + " pixels");
  }
  const std::size_t num_pixels = static_cast<std::size_t>(image.width) * image.height;
  if (image.pixels.size() != num_pixels) {
    Fail(where, "image is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                    " but holds " + std::to_string(image.pixels.size()) + " pixels");
  }
  std::vector<std::uint8_t> bytes(num_pixels * 4);
  for (std::size_t i = 0; i < num_pixels; ++i) EncodePixel(image.pixels[i], &bytes[i * 4]);
  WriteFileAtomically(path, [&](const std::filesystem::path& tmp) {
    WriteEncoded(tmp, where, bytes, image.width, image.height);
  });
}

}  // namespace tessera::io
