// OpenEXR output and read-back: colour (half RGBA) plus the visibility of
// sample 0 per pixel (float Z, uint primId/meshId; for A-buffer frames those
// of the front fragment, and fragment count, coverage, overflow), ZIP
// compressed, written through WriteFileAtomically. OpenEXR's Iex exceptions become tessera::Error.
#include <ImfChannelList.h>
#include <ImfCompressionAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <half.h>

#include <bit>
#include <exception>
#include <string>
#include <vector>

#include "io/io.h"

namespace tessera::io {
namespace {

/// Reading allocates width × height values per channel before OpenEXR checks
/// the pixel data, so a corrupt header could ask for anything. 2^28 pixels
/// (16384², 1 GiB per float channel) is far beyond any frame tessera makes.
constexpr std::int64_t kMaxReadPixels = std::int64_t{1} << 28;

std::string SizeText(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

void CheckSizes(const std::string& where, const Image& color, const VisibilityBuffer& buffer) {
  if (color.width <= 0 || color.height <= 0) {
    Fail(where, "cannot write an OpenEXR of " + SizeText(color.width, color.height) + " pixels");
  }
  if (color.width != buffer.width || color.height != buffer.height) {
    Fail(where, "colour is " + SizeText(color.width, color.height) +
                    " but the visibility buffer is " + SizeText(buffer.width, buffer.height));
  }
  const std::size_t num_pixels = static_cast<std::size_t>(color.width) * color.height;
  if (color.pixels.size() != num_pixels) {
    Fail(where, "colour image holds " + std::to_string(color.pixels.size()) + " pixels, not " +
                    std::to_string(num_pixels));
  }
  const std::size_t num_samples = num_pixels * buffer.pattern.offsets.size();
  if (buffer.pattern.offsets.empty() || buffer.depth.size() != num_samples ||
      buffer.mesh_id.size() != num_samples || buffer.prim_id.size() != num_samples) {
    Fail(where, "visibility buffer arrays do not match " + SizeText(buffer.width, buffer.height) +
                    " pixels × " + std::to_string(buffer.pattern.count()) + " samples");
  }
}

/// The channels as OpenEXR slices read them: interleaved half RGBA, and one
/// planar array per visibility channel (sample 0 of each pixel).
struct ExrPlanes {
  std::vector<half> rgba;
  std::vector<float> z;
  std::vector<std::uint32_t> prim_id;
  std::vector<std::uint32_t> mesh_id;
  // A-buffer frames only (empty otherwise): per pixel list length, covered
  // fraction of the samples and the overflow flag.
  std::vector<std::uint32_t> fragments;
  std::vector<float> coverage;
  std::vector<std::uint32_t> approximated;
};

ExrPlanes GatherPlanes(const Image& color, const VisibilityBuffer& buffer) {
  const std::size_t n = color.pixels.size();
  ExrPlanes planes;
  planes.rgba.resize(n * 4);
  planes.z.resize(n);
  planes.prim_id.resize(n);
  planes.mesh_id.resize(n);
  for (int y = 0; y < color.height; ++y) {
    for (int x = 0; x < color.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * color.width + x;
      const std::size_t s0 = buffer.Index(x, y, 0);
      for (int c = 0; c < 4; ++c) planes.rgba[i * 4 + c] = half(color.pixels[i][c]);
      planes.z[i] = buffer.depth[s0];
      planes.prim_id[i] = buffer.prim_id[s0];
      planes.mesh_id[i] = buffer.mesh_id[s0];
    }
  }
  return planes;
}

void WritePlanes(const std::filesystem::path& tmp, ExrPlanes& planes, int width, int height) {
  Imf::Header header(width, height);
  header.compression() = Imf::ZIP_COMPRESSION;
  const char* const kRgbaNames[4] = {"R", "G", "B", "A"};
  for (const char* name : kRgbaNames) header.channels().insert(name, Imf::Channel(Imf::HALF));
  header.channels().insert("Z", Imf::Channel(Imf::FLOAT));
  header.channels().insert("primId", Imf::Channel(Imf::UINT));
  header.channels().insert("meshId", Imf::Channel(Imf::UINT));

  const Imath::Box2i window = header.dataWindow();
  Imf::FrameBuffer frame;
  for (int c = 0; c < 4; ++c) {
    frame.insert(kRgbaNames[c], Imf::Slice::Make(Imf::HALF, planes.rgba.data() + c, window,
                                                 4 * sizeof(half), 4 * sizeof(half) * width));
  }
  frame.insert("Z", Imf::Slice::Make(Imf::FLOAT, planes.z.data(), window));
  frame.insert("primId", Imf::Slice::Make(Imf::UINT, planes.prim_id.data(), window));
  frame.insert("meshId", Imf::Slice::Make(Imf::UINT, planes.mesh_id.data(), window));
  if (!planes.fragments.empty()) {
    header.channels().insert("fragments", Imf::Channel(Imf::UINT));
    header.channels().insert("coverage", Imf::Channel(Imf::FLOAT));
    header.channels().insert("approximated", Imf::Channel(Imf::UINT));
    frame.insert("fragments", Imf::Slice::Make(Imf::UINT, planes.fragments.data(), window));
    frame.insert("coverage", Imf::Slice::Make(Imf::FLOAT, planes.coverage.data(), window));
    frame.insert("approximated",
                 Imf::Slice::Make(Imf::UINT, planes.approximated.data(), window));
  }

  Imf::OutputFile file(tmp.c_str(), header);
  file.setFrameBuffer(frame);
  file.writePixels(height);
}

void CheckFragmentSizes(const std::string& where, const Image& color, const FragmentBuffer& b) {
  if (color.width <= 0 || color.height <= 0) {
    Fail(where, "cannot write an OpenEXR of " + SizeText(color.width, color.height) + " pixels");
  }
  if (color.width != b.width || color.height != b.height ||
      color.pixels.size() != b.num_pixels()) {
    Fail(where, "colour is " + SizeText(color.width, color.height) +
                    " but the fragment buffer is " + SizeText(b.width, b.height));
  }
  if (b.first.size() != b.num_pixels() + 1 || b.first.back() != b.fragments.size() ||
      b.approximated.size() != b.num_pixels() || b.pattern.count() < 1 ||
      b.pattern.count() > kMaxFragmentSamples) {
    Fail(where, "fragment buffer arrays do not match " + SizeText(b.width, b.height) +
                    " pixels");
  }
}

ExrPlanes GatherFragmentPlanes(const Image& color, const FragmentBuffer& b) {
  const std::size_t n = color.pixels.size();
  ExrPlanes planes;
  planes.rgba.resize(n * 4);
  planes.z.assign(n, ClearDepth(b.depth_format));
  planes.prim_id.assign(n, kNoHit);
  planes.mesh_id.assign(n, kNoHit);
  planes.fragments.resize(n);
  planes.coverage.resize(n);
  planes.approximated.resize(n);
  const std::uint64_t full = b.FullMask();
  for (std::size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 4; ++c) planes.rgba[i * 4 + c] = half(color.pixels[i][c]);
    const std::uint32_t begin = b.first[i], end = b.first[i + 1];
    if (end < begin || end > b.fragments.size()) {
      Fail("fragment buffer", "pixel " + std::to_string(i) + " has a malformed list");
    }
    std::uint64_t covered = 0;
    for (std::uint32_t f = begin; f < end; ++f) covered |= b.fragments[f].coverage;
    if (end > begin) {
      planes.z[i] = b.fragments[begin].depth;
      planes.prim_id[i] = b.fragments[begin].prim_id;
      planes.mesh_id[i] = b.fragments[begin].mesh_id;
    }
    planes.fragments[i] = end - begin;
    planes.coverage[i] = static_cast<float>(std::popcount(covered & full)) /
                         static_cast<float>(b.pattern.count());
    planes.approximated[i] = b.approximated[i];
  }
  return planes;
}

std::string CompressionName(Imf::Compression compression) {
  switch (compression) {
    case Imf::NO_COMPRESSION: return "none";
    case Imf::RLE_COMPRESSION: return "rle";
    case Imf::ZIPS_COMPRESSION: return "zips";
    case Imf::ZIP_COMPRESSION: return "zip";
    case Imf::PIZ_COMPRESSION: return "piz";
    case Imf::PXR24_COMPRESSION: return "pxr24";
    case Imf::B44_COMPRESSION: return "b44";
    case Imf::B44A_COMPRESSION: return "b44a";
    case Imf::DWAA_COMPRESSION: return "dwaa";
    case Imf::DWAB_COMPRESSION: return "dwab";
    default: return "unknown";
  }
}

ExrImage ReadFile(const std::filesystem::path& path) {
  Imf::InputFile file(path.c_str());
  const Imf::Header& header = file.header();
  const Imath::Box2i window = header.dataWindow();
  const std::int64_t width = std::int64_t{window.max.x} - window.min.x + 1;
  const std::int64_t height = std::int64_t{window.max.y} - window.min.y + 1;
  if (width <= 0 || height <= 0 || width * height > kMaxReadPixels) {
    Fail(path.string(), "data window of " + std::to_string(width) + "x" + std::to_string(height) +
                            " pixels is empty or larger than 2^28 pixels");
  }
  ExrImage image;
  image.width = static_cast<int>(width);
  image.height = static_cast<int>(height);
  image.compression = CompressionName(header.compression());
  const std::size_t n = static_cast<std::size_t>(width * height);
  Imf::FrameBuffer frame;
  for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
    if (it.channel().xSampling != 1 || it.channel().ySampling != 1) {
      Fail(path.string(), std::string("channel ") + it.name() + " is subsampled (unsupported)");
    }
    ExrChannel& channel = image.channels[it.name()];
    if (it.channel().type == Imf::UINT) {
      channel.type = ExrChannel::Type::kUint;
      channel.uints.resize(n);
      frame.insert(it.name(), Imf::Slice::Make(Imf::UINT, channel.uints.data(), window));
    } else {
      channel.type = it.channel().type == Imf::HALF ? ExrChannel::Type::kHalf
                                                    : ExrChannel::Type::kFloat;
      channel.values.resize(n);
      frame.insert(it.name(), Imf::Slice::Make(Imf::FLOAT, channel.values.data(), window));
    }
  }
  file.setFrameBuffer(frame);
  file.readPixels(window.min.y, window.max.y);
  return image;
}

// Writes the planes to a temporary beside `path`, then renames it over `path`.
void WritePlanesAtomically(const std::filesystem::path& path, ExrPlanes& planes, int width,
                           int height) {
  WriteFileAtomically(path, [&](const std::filesystem::path& tmp) {
    try {
      WritePlanes(tmp, planes, width, height);
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      // Iex::BaseExc derives from std::exception; its text names the
      // temporary, so the message leads with the file the caller asked for.
      Fail(path.string(), std::string("cannot write OpenEXR: ") + e.what());
    }
  });
}

}  // namespace

void WriteExr(const std::filesystem::path& path, const Image& color,
              const VisibilityBuffer& buffer) {
  CheckSizes(path.string(), color, buffer);
  ExrPlanes planes = GatherPlanes(color, buffer);
  WritePlanesAtomically(path, planes, color.width, color.height);
}

void WriteExr(const std::filesystem::path& path, const Image& color,
              const FragmentBuffer& fragments) {
  CheckFragmentSizes(path.string(), color, fragments);
  ExrPlanes planes = GatherFragmentPlanes(color, fragments);
  WritePlanesAtomically(path, planes, color.width, color.height);
}

ExrImage ReadExr(const std::filesystem::path& path) {
  try {
    return ReadFile(path);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    Fail(path.string(), std::string("cannot read OpenEXR: ") + e.what());
  }
}

}  // namespace tessera::io
