// `tessera view` driven by real X events: an Xvfb server, the viewer saving
// every frame (--screenshot-dir), xdotool typing keys and turning the wheel.
// Each toggle must change the picture as the lecture's exercise says, and
// toggling back must restore it; the viewer's log says which frames needed a
// new renderer. Missing Xvfb/xdotool is a failure, not a skip.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <png.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli/run_program.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

/// Rows at the top of a 200-pixel-wide window that hold the status line
/// (one 8-row glyph cell plus 2 rows of margin at scale 1, and slack).
constexpr int kStatusRows = 12;
constexpr int kWidth = 200, kHeight = 150;

bool OnPath(const std::string& program) {
  return std::system(("command -v " + program + " >/dev/null 2>&1").c_str()) == 0;
}

/// A child process, terminated (SIGTERM, then SIGKILL) and reaped when dropped.
class Child {
 public:
  Child(const std::vector<std::string>& argv, const std::vector<std::string>& extra_env,
        const posix_spawn_file_actions_t* actions = nullptr) {
    std::vector<char*> args, env;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    // extra_env ("NAME=value") replaces the inherited variable of that name.
    const auto overridden = [&](const char* e) {
      return std::any_of(extra_env.begin(), extra_env.end(), [&](const std::string& x) {
        return x.compare(0, x.find('=') + 1, e, 0, x.find('=') + 1) == 0;
      });
    };
    for (char** e = environ; *e; ++e) {
      if (!overridden(*e)) env.push_back(*e);
    }
    for (const std::string& e : extra_env) env.push_back(const_cast<char*>(e.c_str()));
    env.push_back(nullptr);
    if (posix_spawnp(&pid_, args[0], actions, nullptr, args.data(), env.data()) != 0) {
      pid_ = -1;
    }
  }
  ~Child() {
    if (pid_ <= 0 || Exited(milliseconds(0))) return;
    kill(pid_, SIGTERM);
    if (!Exited(milliseconds(3000))) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  bool started() const { return pid_ > 0; }
  /// True once the process has exited (within `timeout`); status() then holds
  /// its wait status.
  bool Exited(milliseconds timeout) {
    if (reaped_) return true;
    const auto end = Clock::now() + timeout;
    do {
      if (waitpid(pid_, &status_, WNOHANG) == pid_) return reaped_ = true;
      std::this_thread::sleep_for(milliseconds(20));
    } while (Clock::now() < end);
    return false;
  }
  int status() const { return status_; }

 private:
  pid_t pid_ = -1;
  int status_ = 0;
  bool reaped_ = false;
};

/// Xvfb on a free display it picks itself (-displayfd writes the number).
class XServer {
 public:
  XServer() {
    int fds[2];
    if (pipe(fds) != 0) return;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    server_ = std::make_unique<Child>(
        std::vector<std::string>{"Xvfb", "-displayfd", std::to_string(fds[1]), "-screen", "0",
                                 "640x480x24", "-nolisten", "tcp"},
        std::vector<std::string>{}, &actions);
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    // Xvfb writes the number and the newline separately; closing the pipe
    // before the newline arrives would kill the server (EPIPE).
    std::string number;
    const auto end = Clock::now() + std::chrono::seconds(10);
    char c = 0;
    pollfd p{fds[0], POLLIN, 0};
    while (Clock::now() < end && poll(&p, 1, 100) >= 0) {
      if (!(p.revents & (POLLIN | POLLHUP))) continue;
      if (read(fds[0], &c, 1) != 1 || c == '\n') break;
      number += c;
    }
    close(fds[0]);
    if (c == '\n' && !number.empty()) display_ = ":" + number;
  }
  const std::string& display() const { return display_; }

 private:
  std::unique_ptr<Child> server_;
  std::string display_;
};

struct Png {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  /// Rows below the status line.
  std::vector<std::uint8_t> Picture() const {
    return {rgb.begin() + kStatusRows * width * 3, rgb.end()};
  }
  std::vector<std::uint8_t> Status() const {
    return {rgb.begin(), rgb.begin() + kStatusRows * width * 3};
  }
};

Png ReadPng(const fs::path& path) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  Png out;
  if (!png_image_begin_read_from_file(&image, path.c_str())) return out;
  image.format = PNG_FORMAT_RGB;
  out.rgb.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, out.rgb.data(), 0, nullptr)) return {};
  out.width = static_cast<int>(image.width);
  out.height = static_cast<int>(image.height);
  return out;
}

/// One frame of the viewer: the screenshot, and the status line of its log
/// line with the frame time removed. The status the window shows is cut at
/// the window's edge (33 glyphs at 200 px: the knobs after the triangle
/// counts do not fit) and starts with the frame time, which two frames can
/// share by chance, so the knobs are asserted from the log, not the pixels.
struct ViewFrame {
  Png png;
  std::string status;
  bool new_renderer = false;  ///< the log says this frame built a new renderer
  std::vector<std::uint8_t> Picture() const { return png.Picture(); }
  bool Shows(const std::string& words) const {
    return status.find(words) != std::string::npos;
  }
};

/// Frame `index`'s log line, "tessera: view: frame N: T ms  STATUS[  (new
/// renderer)]", into `frame`; false (and a failed expectation) when the line
/// is not that.
bool ParseFrameLine(const std::string& line, std::size_t index, ViewFrame& frame) {
  static const std::regex kLine(
      R"(tessera: view: frame (\d+): [0-9.]+ ms  (.*?)(  \(new renderer\))?)");
  std::smatch m;
  const bool ok = std::regex_match(line, m, kLine) && m[1] == std::to_string(index);
  EXPECT_TRUE(ok) << "log line of frame " << index << ": " << line;
  if (ok) {
    frame.status = m[2].str();
    frame.new_renderer = m[3].matched;
  }
  return ok;
}

std::vector<fs::path> Frames(const fs::path& dir) {
  static const std::regex kName(R"(frame-\d{6}\.png)");
  std::vector<fs::path> frames;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (std::regex_match(e.path().filename().string(), kName)) frames.push_back(e.path());
  }
  std::sort(frames.begin(), frames.end());
  return frames;
}

/// The viewer under test, its screenshots, its log (stderr: one line per
/// frame) and the X display it runs on.
class ViewSession {
 public:
  ViewSession(const std::string& display, const fs::path& dir, const std::string& options)
      : display_(display), dir_(dir), log_(dir / "view.log") {
    std::vector<std::string> argv = {TESSERA_BINARY, "view"};
    const std::string scene = std::string(TESSERA_SOURCE_DIR) + "/scenes/cube.json";
    for (const std::string& a : {scene, std::string("--width"), std::to_string(kWidth),
                                 std::string("--height"), std::to_string(kHeight),
                                 std::string("--screenshot-dir"), dir.string()}) {
      argv.push_back(a);
    }
    std::istringstream words(options);
    for (std::string w; words >> w;) argv.push_back(w);
    // Under the sanitizer build, SDL's D-Bus session (screen saver
    // inhibition) leaves allocations inside libdbus at exit that no SDL call
    // releases; leak checking is off for the viewer process, every other
    // sanitizer check stays on.
    const char* asan = std::getenv("ASAN_OPTIONS");
    const std::string asan_options =
        "ASAN_OPTIONS=" + std::string(asan ? asan : "") + (asan ? ":" : "") + "detect_leaks=0";
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 2, log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    view_ = std::make_unique<Child>(
        argv, std::vector<std::string>{"DISPLAY=" + display, asan_options}, &actions);
    posix_spawn_file_actions_destroy(&actions);
  }
  Child& process() { return *view_; }

  /// What the viewer wrote to stderr so far.
  std::string Log() const {
    std::ifstream in(log_);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  /// The log's per-frame lines ("tessera: view: STATUS"), in order.
  std::vector<std::string> FrameLines() const {
    std::vector<std::string> lines;
    std::istringstream in(Log());
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("tessera: view: ", 0) == 0) lines.push_back(line);
    }
    return lines;
  }

  /// Runs xdotool on the display; true when it succeeded.
  bool Xdo(const std::string& args) const {
    return std::system(("DISPLAY=" + display_ + " timeout 10 xdotool " + args +
                        " >/dev/null 2>&1").c_str()) == 0;
  }
  /// The next frame the viewer saves (it saves one per change of state, in
  /// order) and its log line, read once both are complete; an empty frame
  /// after 20 s without them. The log line is written after the screenshot,
  /// so waiting for it also orders the two.
  ViewFrame Settle() {
    const auto end = Clock::now() + std::chrono::seconds(20);
    while (Clock::now() < end) {
      const std::vector<std::string> lines = FrameLines();
      if (lines.size() > seen_ && Frames(dir_).size() > seen_) {
        ViewFrame frame;
        frame.png = ReadPng(Frames(dir_)[seen_]);
        ParseFrameLine(lines[seen_], seen_, frame);
        ++seen_;
        return frame;
      }
      std::this_thread::sleep_for(milliseconds(25));
    }
    return {};
  }
  /// Frames saved so far, and how many of them Settle returned.
  std::size_t saved() const { return Frames(dir_).size(); }
  std::size_t seen() const { return seen_; }
  ViewFrame Key(const std::string& key) {
    EXPECT_TRUE(Xdo("key " + key)) << "xdotool key " << key;
    return Settle();
  }

 private:
  std::string display_;
  fs::path dir_;
  fs::path log_;
  std::unique_ptr<Child> view_;
  std::size_t seen_ = 0;
};

TEST(CliView, PrerequisitesAreInstalled) {
  EXPECT_TRUE(OnPath("Xvfb")) << "Xvfb is not on PATH: the viewer's test needs an X server "
                                 "(./tools/deps installs xvfb)";
  EXPECT_TRUE(OnPath("xdotool")) << "xdotool is not on PATH: the viewer's test sends X events "
                                    "with it (./tools/deps installs xdotool)";
}

TEST(CliView, WithoutDisplayFailsWithClearError) {
  // Without an X or Wayland display SDL falls back to drawing off screen,
  // which the viewer refuses unless SDL_VIDEODRIVER asks for it.
  const std::string cmd = "env -u DISPLAY -u WAYLAND_DISPLAY -u SDL_VIDEODRIVER " +
                          std::string(TESSERA_BINARY) +
                          " view " + TESSERA_SOURCE_DIR + "/scenes/cube.json --frames 1 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  const int status = pclose(pipe);
  ASSERT_TRUE(WIFEXITED(status)) << out;
  EXPECT_EQ(WEXITSTATUS(status), 2) << out;
  EXPECT_NE(out.find("view: cannot open a window"), std::string::npos) << out;
}

TEST(CliView, BadInputFailsBeforeOpeningAWindow) {
  const std::string scenes = std::string(TESSERA_SOURCE_DIR) + "/scenes/";
  const auto missing = tessera::testing::RunProgram("view " + scenes + "no_such_scene.json");
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  EXPECT_NE(missing.output.find("no_such_scene.json"), std::string::npos) << missing.output;
  const auto frames = tessera::testing::RunProgram("view " + scenes + "cube.json --frames -1");
  EXPECT_EQ(frames.exit_code, 2) << frames.output;
  EXPECT_NE(frames.output.find("--frames"), std::string::npos) << frames.output;
  const auto shading = tessera::testing::RunProgram("view " + scenes + "cube.json --shading x");
  EXPECT_EQ(shading.exit_code, 2) << shading.output;
  EXPECT_NE(shading.output.find("--shading"), std::string::npos) << shading.output;
  const auto stats = tessera::testing::RunProgram("view " + scenes + "cube.json --stats s.json");
  EXPECT_EQ(stats.exit_code, 2) << stats.output;
  EXPECT_NE(stats.output.find("--frames"), std::string::npos) << stats.output;
}

TEST(CliView, FramesWithStatsOrbitAFullTurnAndWriteEveryFrameTime) {
  ASSERT_TRUE(OnPath("Xvfb")) << "./tools/deps installs xvfb";
  const fs::path dir = tessera::testing::FreshTestDir("tessera-view-bench-");
  XServer x;
  ASSERT_FALSE(x.display().empty());
  ViewSession view(x.display(), dir, "--frames 3 --stats " + (dir / "v.json").string());
  ASSERT_TRUE(view.process().Exited(milliseconds(20000))) << view.Log();
  ASSERT_TRUE(WIFEXITED(view.process().status())) << view.Log();
  EXPECT_EQ(WEXITSTATUS(view.process().status()), 0) << view.Log();
  std::ifstream in(dir / "v.json");
  const nlohmann::json stats = nlohmann::json::parse(in);
  // Three frame times (render to screen) and the window's size.
  ASSERT_TRUE(stats["frame_ms"].is_array()) << stats;
  ASSERT_EQ(stats["frame_ms"].size(), 3u) << stats;
  for (const auto& ms : stats["frame_ms"]) EXPECT_GT(ms.get<double>(), 0.0);
  EXPECT_EQ(stats["frames"], 3);
  EXPECT_EQ(stats["width"], kWidth);
  EXPECT_EQ(stats["height"], kHeight);
  // A third of a turn per frame: the cube seen from three sides, each
  // frame saved as it was shown.
  ASSERT_EQ(Frames(dir).size(), 3u);
  std::vector<std::vector<std::uint8_t>> pictures;
  for (const fs::path& f : Frames(dir)) pictures.push_back(ReadPng(f).Picture());
  for (int i = 1; i < 3; ++i) EXPECT_NE(pictures[i], pictures[0]) << "frame " << i;
  fs::remove_all(dir);
}

/// Xvfb and the viewer on scenes/cube.json (no culling, one thread), the
/// first frame read and the pointer over the window.
class CliViewSession : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(OnPath("Xvfb") && OnPath("xdotool"))
        << "Xvfb and xdotool are required (./tools/deps installs them)";
    dir_ = tessera::testing::FreshTestDir("tessera-view-");
    x_ = std::make_unique<XServer>();
    ASSERT_FALSE(x_->display().empty()) << "Xvfb did not report a display within 10 s";
    view_ = std::make_unique<ViewSession>(x_->display(), dir_, "--cull none --threads 1");
    ASSERT_TRUE(view_->process().started());
    first_ = view_->Settle();
    ASSERT_EQ(first_.png.width, kWidth) << "no first frame within 20 s";
    ASSERT_EQ(first_.png.height, kHeight);
    // Keyboard focus follows the pointer on a server without a window manager.
    ASSERT_TRUE(view_->Xdo("search --sync --name \"tessera view\" mousemove --window %1 100 75"));
  }
  void TearDown() override {
    if (HasFailure() && view_) std::cerr << "the viewer's log:\n" << view_->Log();
    view_.reset();
    x_.reset();
    fs::remove_all(dir_);
  }
  /// 'q' closes the viewer, which exits with status 0.
  void ExpectQuitKeyCloses() {
    ASSERT_TRUE(view_->Xdo("key q"));
    ASSERT_TRUE(view_->process().Exited(milliseconds(10000))) << "q did not close the viewer";
    EXPECT_TRUE(WIFEXITED(view_->process().status()));
    EXPECT_EQ(WEXITSTATUS(view_->process().status()), 0);
    // One frame per change of state: nothing was rendered that was not asked.
    EXPECT_EQ(view_->saved(), view_->seen());
    EXPECT_EQ(view_->FrameLines().size(), view_->seen());
  }

  fs::path dir_;
  std::unique_ptr<XServer> x_;
  std::unique_ptr<ViewSession> view_;
  ViewFrame first_;  ///< depth test on, no culling, flat shading, f32-reversed
};

TEST_F(CliViewSession, ShadingDepthFormatAndCameraKeysChangeTheFrame) {
  EXPECT_TRUE(first_.Shows("drawn 12 backface 0  depth test on  cull none  flat  f32-reversed"))
      << first_.status;
  // Culling a closed cube's back faces changes nothing the depth test shows,
  // only the status line, whose triangle counts are in the part the window
  // shows.
  const ViewFrame culled = view_->Key("b");
  ASSERT_EQ(culled.png.width, kWidth);
  EXPECT_EQ(culled.Picture(), first_.Picture());
  EXPECT_NE(culled.png.Status(), first_.png.Status());
  EXPECT_TRUE(culled.Shows("cull backface  flat  f32-reversed")) << culled.status;
  EXPECT_FALSE(culled.Shows("backface 0 ")) << culled.status;
  // Shading: flat → gouraud differs; four more steps come back to flat.
  const ViewFrame gouraud = view_->Key("s");
  EXPECT_NE(gouraud.Picture(), first_.Picture());
  EXPECT_TRUE(gouraud.Shows("cull backface  gouraud  f32-reversed")) << gouraud.status;
  for (int i = 0; i < 3; ++i) view_->Key("s");
  const ViewFrame flat = view_->Key("s");
  EXPECT_EQ(flat.Picture(), first_.Picture());
  EXPECT_EQ(flat.status, culled.status);
  // Depth format: the line changes, the picture of a lone cube does not.
  const ViewFrame f32 = view_->Key("f");
  EXPECT_EQ(f32.Picture(), first_.Picture());
  EXPECT_TRUE(f32.Shows("cull backface  flat  f32") && !f32.Shows("f32-reversed"))
      << f32.status;
  // Wheel up zooms in: the cube grows; 'r' returns to the scene's camera.
  ASSERT_TRUE(view_->Xdo("click 4"));
  EXPECT_NE(view_->Settle().Picture(), first_.Picture());
  EXPECT_EQ(view_->Key("r").Picture(), f32.Picture());
  // A drag orbits the eye.
  ASSERT_TRUE(view_->Xdo("mousedown 1 mousemove_relative 30 0 mouseup 1"));
  EXPECT_NE(view_->Settle().Picture(), first_.Picture());
  ExpectQuitKeyCloses();
}

TEST_F(CliViewSession, KeepsItsRendererUntilTheRenderOptionsChange) {
  // Shading and the camera are not render options: the renderer of the
  // first frame draws them. Backface culling and the depth format are: each
  // builds a new renderer, which the frames after it keep.
  std::vector<ViewFrame> frames = {first_};
  frames.push_back(view_->Key("s"));  // shading
  ASSERT_TRUE(view_->Xdo("click 4"));  // zoom in
  frames.push_back(view_->Settle());
  frames.push_back(view_->Key("b"));  // cull: new renderer
  frames.push_back(view_->Key("r"));  // camera home
  frames.push_back(view_->Key("f"));  // depth format: new renderer
  frames.push_back(view_->Key("s"));
  EXPECT_NE(frames[1].Picture(), first_.Picture());
  EXPECT_NE(frames[2].Picture(), frames[1].Picture());
  EXPECT_TRUE(frames[3].Shows("cull backface  gouraud  f32-reversed")) << frames[3].status;
  EXPECT_TRUE(frames[5].Shows("cull backface  gouraud  f32") &&
              !frames[5].Shows("f32-reversed"))
      << frames[5].status;
  ExpectQuitKeyCloses();
  ASSERT_EQ(view_->FrameLines().size(), 7u);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const bool expect_new = i == 0 || i == 3 || i == 5;
    EXPECT_EQ(frames[i].new_renderer, expect_new) << "frame " << i << ": " << frames[i].status;
  }
}

}  // namespace
