// The scalar references of the A-buffer's lane kernels (detail/abuffer.h):
// TriangleCovers and SampleDepth per sample, in the
// simplest loops: the oracles the Highway kernels of abuffer_simd.cpp are
// tested against on every target, bit for bit.
#include <bit>
#include <cstddef>
#include <cstdint>

#include "raster/detail/abuffer.h"
#include "raster/detail/fixed.h"
#include "raster/detail/tile.h"

namespace tessera::raster::detail {

void DepthTestReference(const RasterTriangle& t, const SampleContext& context,
                        const DepthPixel& pixel, float* depth, std::uint32_t* owner) {
  const int bits = context.subpixel_bits;
  for (std::uint64_t m = pixel.mask; m != 0; m &= m - 1) {
    const int s = std::countr_zero(m);
    const std::int64_t sx = SampleToFixed(pixel.px, (*context.sample_x)[s], bits);
    const std::int64_t sy = SampleToFixed(pixel.py, (*context.sample_y)[s], bits);
    const float d = SampleDepth(t, sx, sy, bits, context.format);
    if (!Closer(context.format, d, depth[s])) continue;
    depth[s] = d;
    owner[s] = pixel.id;
  }
}

void FrontSamplesReference(const RasterTriangle& t, const SampleContext& context,
                           const DepthPixel& pixel, const float* opaque, FrontSamples& out) {
  const int bits = context.subpixel_bits;
  out = FrontSamples{};
  for (std::uint64_t m = pixel.mask; m != 0; m &= m - 1) {
    const int s = std::countr_zero(m);
    const std::int64_t sx = SampleToFixed(pixel.px, (*context.sample_x)[s], bits);
    const std::int64_t sy = SampleToFixed(pixel.py, (*context.sample_y)[s], bits);
    const float d = SampleDepth(t, sx, sy, bits, context.format);
    if (Closer(context.format, d, opaque[s])) {
      if (out.front == 0) {
        out.nearest = out.farthest = d;
      } else {
        if (Closer(context.format, d, out.nearest)) out.nearest = d;
        if (Closer(context.format, out.farthest, d)) out.farthest = d;
      }
      out.front |= std::uint64_t{1} << s;
    } else if (!Closer(context.format, opaque[s], d)) {
      out.undecided |= std::uint64_t{1} << s;
    }
  }
}

int FrontBlockReference(const SampleContext& context, const FrontBlock& block, FrontPixel* out) {
  const RasterTriangle& t = *block.triangle;
  const std::size_t samples = context.sample_x->size();
  DepthPixel pixel{&t.depth, block.offsets, 0, 0, 0, block.reversed, 0};
  int n = 0;
  for (int py = block.y0; py <= block.y1; ++py) {
    const float* opaque =
        block.opaque + static_cast<std::size_t>(py - block.y0) * block.opaque_row_stride;
    for (int px = block.x0; px <= block.x1; ++px, opaque += samples) {
      const std::uint64_t mask =
          block.full ? block.full_mask : CoverageMaskReference(t, context, px, py);
      if (mask == 0) continue;
      pixel.px = px;
      pixel.py = py;
      pixel.mask = mask;
      FrontPixel& p = out[n++];
      p.px = px;
      p.py = py;
      p.mask = mask;
      FrontSamplesReference(t, context, pixel, opaque, p.front);
    }
  }
  return n;
}

void OpaqueRectReference(const RasterTriangle& t, const SampleContext& context,
                         const OpaqueRect& rect) {
  const std::size_t samples = context.sample_x->size();
  const std::uint64_t all = samples >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << samples) - 1;
  for (int py = rect.y0; py <= rect.y1; ++py) {
    for (int px = rect.x0; px <= rect.x1; ++px) {
      const std::size_t base =
          static_cast<std::size_t>(py - rect.y0) * rect.row_stride + (px - rect.x0) * samples;
      const std::uint64_t mask = rect.full ? all : CoverageMaskReference(t, context, px, py);
      const DepthPixel pixel{&t.depth, nullptr, px, py, mask, rect.reversed, rect.id};
      DepthTestReference(t, context, pixel, rect.depth + base, rect.owner + base);
    }
  }
}

std::uint64_t CoverageMaskReference(const RasterTriangle& t, const SampleContext& context, int px,
                                    int py) {
  const int bits = context.subpixel_bits;
  std::uint64_t mask = 0;
  for (std::size_t s = 0; s < context.sample_x->size(); ++s) {
    const std::int64_t sx = SampleToFixed(px, (*context.sample_x)[s], bits);
    const std::int64_t sy = SampleToFixed(py, (*context.sample_y)[s], bits);
    if (TriangleCovers(t.edges, sx, sy)) mask |= std::uint64_t{1} << s;
  }
  return mask;
}

}  // namespace tessera::raster::detail
