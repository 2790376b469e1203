// The Mesa llvmpipe peer: an OpenGL 3.3 core context on EGL's surfaceless
// platform, drawing into a width × height framebuffer object (RGBA8 colour,
// 24-bit depth). Meshes are uploaded once as VBO/IBO; a frame is
// glClear + glDrawElements + glFinish, nothing else.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "scene/scene.h"

namespace tessera::bench {

/// What the peer's fragment shader computes.
enum class GlShading {
  kDepthOnly,  ///< colour writes masked off, an empty fragment shader
  kFlat,       ///< the face normal from screen derivatives, one directional light
};

/// One llvmpipe context. llvmpipe reads LP_NUM_THREADS when its screen is
/// created, so the constructor sets it (with LIBGL_ALWAYS_SOFTWARE and
/// GALLIUM_DRIVER=llvmpipe) before eglInitialize and the thread count is
/// fixed for the object's life. Only one may exist at a time (EGL returns the
/// same display for the same platform). Throws Error when EGL or GL fail.
class LlvmpipeContext {
 public:
  LlvmpipeContext(int width, int height, int threads);
  ~LlvmpipeContext();
  LlvmpipeContext(const LlvmpipeContext&) = delete;
  LlvmpipeContext& operator=(const LlvmpipeContext&) = delete;

  /// Uploads the scene's first mesh (model matrix applied on the GPU side as
  /// part of the view-projection) and replaces any previous one.
  void Upload(const scene::Scene& scene);
  /// One timed frame: clear, draw the uploaded mesh, glFinish.
  void DrawFrame(GlShading shading, bool cull_back_faces = false);
  /// Pixels whose depth is nearer than the far plane after the last frame
  /// (reads the depth buffer back; not part of the timed frame).
  std::int64_t CountCoveredPixels();
  /// GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
  const std::string& renderer() const;
  int threads() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tessera::bench
