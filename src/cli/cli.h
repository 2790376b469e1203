// cli: the `tessera` program's commands. Parsing lives in main.cpp; each
// command here loads, calls the api and prints. Exit codes: 0 success,
// 1 verification failed, 2 bad input or options.
#pragma once

#include <optional>
#include <string>

#include "core/core.h"
#include "scene/scene.h"
#include "shade/shade.h"

namespace tessera::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitVerifyFailed = 1;
inline constexpr int kExitBadInput = 2;

/// Options every rendering command shares, as typed on the command line.
struct CommonArgs {
  std::string scene_path;
  std::optional<int> width;
  std::optional<int> height;
  std::string engine = "default";
  std::string isa = "auto";
  std::string depth = "f32-reversed";
  int subpixel_bits = 8;
  std::string cull = "frustum,small";
  std::string front_face = "ccw";
  int threads = 0;
  int tile_px = 128;
  bool no_robust = false;
  bool drop_nonfinite = false;
  std::string stats_path;
  std::string shading;  ///< empty: the scene file's "shading", else flat
  bool quiet = false;
  // Unset: the scene file's "method", "precision", "samples",
  // "abuffer_budget", "abuffer_order", else zbuffer and RenderOptions'
  // defaults.
  std::optional<std::string> method;
  std::optional<std::string> precision;
  std::optional<int> samples;
  bool no_depth_test = false;
  bool no_hiz = false;
  std::optional<int> abuffer_budget;
  std::optional<std::string> abuffer_order;
};

struct RenderArgs {
  CommonArgs common;
  std::string output;
  int repeat = 1;  ///< render: frames rendered by one renderer (the first fresh)
};

struct VerifyArgs {
  CommonArgs common;
  std::string json_path;
  std::string error_image;
  std::string output;
  long long max_unexplained = 0;
};

/// `tessera view`: an interactive window over the scene.
struct ViewArgs {
  CommonArgs common;
  std::string screenshot_dir;  ///< save every frame as DIR/frame-NNNNNN.png
  int frames = 0;              ///< quit after this many frames (0: when closed)
};

/// The common options as RenderOptions; throws Error naming the bad flag.
/// Flags that are not given take the scene file's "method", "samples" and
/// "abuffer_budget" when `s` is given (the loaded scene), else the defaults.
RenderOptions ParseOptions(const CommonArgs& a, const scene::Scene* s = nullptr);
/// --shading when given, else the scene file's "shading", else flat. Called
/// once before loading (scene null) so a bad option fails before any work.
shade::Shading ParseShadingArg(const std::string& text, const scene::Scene* s = nullptr);
/// Loads the scene and applies the command line's size overrides.
scene::Scene LoadWithOverrides(const CommonArgs& a, Stats& load_stats);

int RunRender(const RenderArgs& args);
int RunTruth(const RenderArgs& args);
int RunVerify(const VerifyArgs& args);
int RunGen(const std::string& name, const std::string& output, bool list);
int RunInfo(const std::string& path, bool drop_nonfinite);
/// Writes the clipping figures (SVG, one per algorithm family) into output_dir.
int RunClip(const std::string& output_dir);
/// Opens the viewer (see docs/exercise.md for its keys); returns when closed.
int RunView(const ViewArgs& args);

}  // namespace tessera::cli
