// `tessera view`: an SDL2 window showing tessera's own frames (api::Renderer,
// then shade::Shade) of a scene. Frames are rendered only when something
// changed, by one renderer kept while the render options stay the same; keys
// toggle the knobs of the lecture's exercise, the mouse orbits and zooms, and
// a status line names the frame time and triangle counts.
#define SDL_MAIN_HANDLED
#include <SDL.h>

#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <memory>
#include <numbers>
#include <optional>
#include <vector>

#include "api/api.h"
#include "cli/cli.h"
#include "cli/view.h"
#include "io/io.h"

namespace tessera::cli {

namespace {

/// Scenes are written for 1080p output; the window starts at most this large
/// (aspect kept) unless --width/--height ask otherwise.
constexpr int kMaxStartWidth = 1280;
constexpr int kMaxStartHeight = 720;
/// Radians of orbit per pixel of drag: a full turn for a ~630 px drag.
constexpr double kOrbitPerPixel = 0.01;
/// Distance factor per wheel notch (10% closer or farther).
constexpr double kZoomPerNotch = 0.9;
constexpr std::uint32_t kTextColor = 0xFFFFFFFFu;

struct SdlDeleter {
  void operator()(SDL_Window* w) const { SDL_DestroyWindow(w); }
  void operator()(SDL_Renderer* r) const { SDL_DestroyRenderer(r); }
  void operator()(SDL_Texture* t) const { SDL_DestroyTexture(t); }
};

/// SDL's video subsystem, one window, a software renderer (exact pixels, no
/// GPU needed) and a streaming texture of the frame's size.
class Window {
 public:
  Window(int width, int height) {
    if (SDL_Init(SDL_INIT_VIDEO) != 0) {
      Fail("view", std::string("cannot open a window (is DISPLAY set?): ") + SDL_GetError());
    }
    // With no display SDL picks a driver that draws nowhere; a viewer that
    // shows nothing is an error unless SDL_VIDEODRIVER asked for it.
    const std::string driver = SDL_GetCurrentVideoDriver();
    if ((driver == "offscreen" || driver == "dummy") && !SDL_getenv("SDL_VIDEODRIVER")) {
      SDL_Quit();
      Fail("view", "cannot open a window: no display (DISPLAY is not set); set "
                   "SDL_VIDEODRIVER=offscreen to render without one");
    }
    window_.reset(SDL_CreateWindow("tessera view", SDL_WINDOWPOS_UNDEFINED,
                                   SDL_WINDOWPOS_UNDEFINED, width, height,
                                   SDL_WINDOW_RESIZABLE));
    if (window_) renderer_.reset(SDL_CreateRenderer(window_.get(), -1, SDL_RENDERER_SOFTWARE));
    if (!renderer_) {
      const std::string why = SDL_GetError();
      window_.reset();
      SDL_Quit();
      Fail("view", "cannot create the window: " + why);
    }
  }
  ~Window() {
    texture_.reset();
    renderer_.reset();
    window_.reset();
    SDL_Quit();
  }
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;

  void SetTitle(const std::string& title) { SDL_SetWindowTitle(window_.get(), title.c_str()); }

  /// Shows the canvas; when `shot` is given, reads back what the window shows.
  void Present(const view::Canvas& canvas, view::Canvas* shot) {
    if (canvas.width != texture_width_ || canvas.height != texture_height_) {
      texture_.reset(SDL_CreateTexture(renderer_.get(), SDL_PIXELFORMAT_ARGB8888,
                                       SDL_TEXTUREACCESS_STREAMING, canvas.width,
                                       canvas.height));
      if (!texture_) Fail("view", std::string("cannot create a texture: ") + SDL_GetError());
      texture_width_ = canvas.width;
      texture_height_ = canvas.height;
    }
    SDL_UpdateTexture(texture_.get(), nullptr, canvas.pixels.data(), canvas.width * 4);
    SDL_RenderClear(renderer_.get());
    SDL_RenderCopy(renderer_.get(), texture_.get(), nullptr, nullptr);
    if (shot) {
      // Read before presenting: afterwards the back buffer is undefined.
      int w = 0, h = 0;
      SDL_GetRendererOutputSize(renderer_.get(), &w, &h);
      shot->width = w;
      shot->height = h;
      shot->pixels.assign(static_cast<std::size_t>(w) * h, 0);
      if (SDL_RenderReadPixels(renderer_.get(), nullptr, SDL_PIXELFORMAT_ARGB8888,
                               shot->pixels.data(), w * 4) != 0) {
        Fail("view", std::string("cannot read the window back: ") + SDL_GetError());
      }
    }
    SDL_RenderPresent(renderer_.get());
  }

 private:
  std::unique_ptr<SDL_Window, SdlDeleter> window_;
  std::unique_ptr<SDL_Renderer, SdlDeleter> renderer_;
  std::unique_ptr<SDL_Texture, SdlDeleter> texture_;
  int texture_width_ = 0, texture_height_ = 0;
};

/// What the keys and the mouse change.
struct ViewState {
  RenderOptions options;
  shade::Shading shading = shade::Shading::kFlat;
  view::Orbit orbit;
  view::Orbit home;  ///< the scene file's camera, restored by 'r'
  bool dragging = false;
  bool dirty = true;   ///< render a new frame
  bool exposed = false;  ///< show the last frame again (the window was uncovered)
  bool shot = false;   ///< 'p': save the next frame
  bool quit = false;
};

shade::Shading NextShading(shade::Shading s) {
  switch (s) {
    case shade::Shading::kNone: return shade::Shading::kAmbient;
    case shade::Shading::kAmbient: return shade::Shading::kFlat;
    case shade::Shading::kFlat: return shade::Shading::kGouraud;
    case shade::Shading::kGouraud: return shade::Shading::kPhong;
    case shade::Shading::kPhong: return shade::Shading::kNone;
  }
  return shade::Shading::kFlat;
}

DepthFormat NextDepth(DepthFormat d) {
  switch (d) {
    case DepthFormat::kF32Reversed: return DepthFormat::kF32;
    case DepthFormat::kF32: return DepthFormat::kU24;
    case DepthFormat::kU24: return DepthFormat::kU16;
    case DepthFormat::kU16: return DepthFormat::kF32Reversed;
  }
  return DepthFormat::kF32Reversed;
}

void OnKey(SDL_Keycode key, ViewState& st) {
  switch (key) {
    case SDLK_ESCAPE: case SDLK_q: st.quit = true; return;
    case SDLK_d: st.options.depth_test = !st.options.depth_test; break;
    case SDLK_b: st.options.cull ^= kCullBackface; break;
    case SDLK_s: st.shading = NextShading(st.shading); break;
    case SDLK_f: st.options.depth = NextDepth(st.options.depth); break;
    case SDLK_r: st.orbit = st.home; break;
    case SDLK_p: st.shot = true; break;
    default: return;
  }
  st.dirty = true;
}

void OnEvent(const SDL_Event& e, scene::Scene& s, ViewState& st) {
  switch (e.type) {
    case SDL_QUIT: st.quit = true; break;
    case SDL_KEYDOWN: OnKey(e.key.keysym.sym, st); break;
    case SDL_MOUSEBUTTONDOWN: st.dragging |= e.button.button == SDL_BUTTON_LEFT; break;
    case SDL_MOUSEBUTTONUP: if (e.button.button == SDL_BUTTON_LEFT) st.dragging = false; break;
    case SDL_MOUSEMOTION:
      if (!st.dragging) break;
      st.orbit.yaw -= kOrbitPerPixel * e.motion.xrel;
      st.orbit.pitch += kOrbitPerPixel * e.motion.yrel;
      st.dirty = true;
      break;
    case SDL_MOUSEWHEEL:
      st.orbit.distance *= std::pow(kZoomPerNotch, e.wheel.y);
      st.dirty = true;
      break;
    case SDL_WINDOWEVENT:
      if (e.window.event == SDL_WINDOWEVENT_SIZE_CHANGED) {
        s.width = std::max(1, e.window.data1);
        s.height = std::max(1, e.window.data2);
      }
      st.dirty |= e.window.event == SDL_WINDOWEVENT_SIZE_CHANGED;
      st.exposed |= e.window.event == SDL_WINDOWEVENT_EXPOSED;
      break;
    default: break;
  }
}

std::int64_t Count(const Stats& stats, const std::string& key) {
  const auto it = stats.counts.find(key);
  return it == stats.counts.end() ? 0 : it->second;
}

std::string StatusLine(const ViewState& st, const Stats& stats, double frame_ms) {
  char line[256];
  std::snprintf(line, sizeof line,
                "%.1f ms  tri %" PRId64 " drawn %" PRId64 " backface %" PRId64
                "  depth test %s  cull %s  %s  %s",
                frame_ms, Count(stats, "triangles.input"), Count(stats, "triangles.rasterized"),
                Count(stats, "triangles.culled.backface"), st.options.depth_test ? "on" : "off",
                CullToString(st.options.cull).c_str(),
                std::string(shade::ToString(st.shading)).c_str(),
                std::string(ToString(st.options.depth)).c_str());
  return line;
}

/// The session's renderer, frame and shaded image, kept from one frame of
/// the window to the next so that the renderer's frame memory, the frame's
/// visibility buffer and the image are reused (new ones would allocate and
/// fault in all three again).
/// The camera, the shading and the window's size are not render options:
/// only a key that changes RenderOptions builds a new renderer.
class FrameSource {
 public:
  /// `s` rendered with `options` (by a new renderer when they differ from
  /// the last frame's); valid until the next call.
  const api::Frame& Render(const scene::Scene& s, const RenderOptions& options) {
    rebuilt_ = !renderer_ || renderer_->options() != options;
    if (rebuilt_) renderer_.emplace(options);
    renderer_->Render(s, frame_);
    return frame_;
  }
  /// Whether the last Render built its renderer.
  bool rebuilt() const { return rebuilt_; }
  /// The image the last frame was shaded into (by the caller).
  Image& image() { return image_; }

 private:
  std::optional<api::Renderer> renderer_;
  api::Frame frame_;
  Image image_;
  bool rebuilt_ = false;
};

/// Renders, shades and draws the status line: one frame of the window.
std::string DrawFrame(scene::Scene& s, const ViewState& st, FrameSource& source,
                      view::Canvas& canvas) {
  const scene::Camera base = s.camera;
  s.camera = view::CameraAt(st.orbit, base);
  const auto start = std::chrono::steady_clock::now();
  const api::Frame& frame = source.Render(s, st.options);
  Image& image = source.image();
  shade::Shade(frame.visibility, s, {st.shading, {}, st.options.threads}, image);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
          .count();
  s.camera = base;
  view::ToCanvas(image, canvas);
  const std::string status = StatusLine(st, frame.stats, ms);
  const int scale = canvas.width >= 1000 ? 2 : 1;
  view::DarkenStrip(canvas, (view::kGlyphHeight + 2) * scale);
  view::DrawText(canvas, 2 * scale, 2 * scale, scale, status, kTextColor);
  return status;
}

/// The window's starting size: the command line's, else the scene's shrunk
/// (by halving, so pixels stay square) until it fits kMaxStart*.
void StartSize(const CommonArgs& a, scene::Scene& s) {
  if (a.width || a.height) return;
  while (s.width > kMaxStartWidth || s.height > kMaxStartHeight) {
    s.width = std::max(1, s.width / 2);
    s.height = std::max(1, s.height / 2);
  }
}

}  // namespace

int RunView(const ViewArgs& args) {
  ViewState st;
  st.options = ParseOptions(args.common);
  ParseShadingArg(args.common.shading);
  if (args.frames < 0) Fail("--frames", "must be 0 (run until closed) or positive");
  // --stats with --frames N is the viewer benchmark: N frames back to back,
  // the eye orbiting a full turn, each frame's time written out.
  const bool benchmark = !args.common.stats_path.empty();
  if (benchmark && args.frames == 0) {
    Fail("--stats", "the viewer writes frame times for --frames N frames; give --frames");
  }
  Stats load_stats;
  scene::Scene s = LoadWithOverrides(args.common, load_stats);
  st.shading = ParseShadingArg(args.common.shading, &s);
  StartSize(args.common, s);
  st.home = st.orbit = view::OrbitOf(s.camera);
  const std::filesystem::path shots = args.screenshot_dir;
  if (!shots.empty()) std::filesystem::create_directories(shots);

  Window window(s.width, s.height);
  FrameSource source;
  view::Canvas canvas, shot;
  int frames = 0, saved = 0;
  std::vector<double> frame_ms;
  while (!st.quit) {
    SDL_Event e;
    // Sleep until an event arrives, then drain the queue so a burst of mouse
    // motion becomes one frame.
    if (!st.dirty && !st.exposed && SDL_WaitEventTimeout(&e, 100)) OnEvent(e, s, st);
    while (SDL_PollEvent(&e)) OnEvent(e, s, st);
    if (st.quit) break;
    if (!st.dirty) {
      // Nothing changed: an uncovered window gets the same frame again,
      // which is not a new frame (no screenshot, no count).
      if (st.exposed && !canvas.pixels.empty()) window.Present(canvas, nullptr);
      st.exposed = false;
      continue;
    }
    st.exposed = false;
    st.dirty = false;
    const auto start = std::chrono::steady_clock::now();
    const std::string status = DrawFrame(s, st, source, canvas);
    window.SetTitle("tessera view: " + status);
    const bool save = !shots.empty() || st.shot;
    window.Present(canvas, save ? &shot : nullptr);
    if (benchmark) {
      frame_ms.push_back(std::chrono::duration<double, std::milli>(
                             std::chrono::steady_clock::now() - start)
                             .count());
    }
    if (save) {
      char name[32];
      std::snprintf(name, sizeof name, "frame-%06d.png", saved++);
      view::WriteScreenshot(shots.empty() ? std::filesystem::path(name) : shots / name, shot);
      st.shot = false;
    }
    if (!args.common.quiet) {
      // Frames count from 0, as --screenshot-dir numbers its files.
      std::fprintf(stderr, "tessera: view: frame %d: %s%s\n", frames, status.c_str(),
                   source.rebuilt() ? "  (new renderer)" : "");
    }
    if (++frames == args.frames) break;
    if (benchmark) {
      st.orbit.yaw += 2.0 * std::numbers::pi / args.frames;
      st.dirty = true;
    }
  }
  if (benchmark) {
    nlohmann::json j;
    j["frame_ms"] = frame_ms;
    j["frames"] = frames;
    j["width"] = s.width;
    j["height"] = s.height;
    j["shading"] = std::string(shade::ToString(st.shading));
    j["options"] = api::OptionsJson(st.options);
    io::WriteJson(args.common.stats_path, j);
  }
  return kExitOk;
}

}  // namespace tessera::cli
