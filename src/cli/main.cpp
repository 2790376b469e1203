// main: the command line grammar (CLI11). Every command's work is in
// commands.cpp; this file only declares options and maps errors to exit codes.
#include <iostream>

#include <CLI/CLI.hpp>

#include "cli/cli.h"

namespace {

using tessera::cli::CommonArgs;

void AddCommonOptions(CLI::App& cmd, CommonArgs& a) {
  cmd.add_option("scene", a.scene_path, "Scene file (JSON, see docs/scene-format.md)")
      ->required();
  cmd.add_option("--width", a.width, "Image width in pixels (overrides the scene)");
  cmd.add_option("--height", a.height, "Image height in pixels (overrides the scene)");
  cmd.add_option("--engine", a.engine, "Rasterizer: reference or tiled (default: the fastest)")
      ->capture_default_str();
  cmd.add_option("--isa", a.isa, "SIMD target: auto, scalar, sse4, avx2, avx512")
      ->capture_default_str();
  cmd.add_option("--depth", a.depth, "Depth format: f32-reversed, f32, u24, u16")
      ->capture_default_str();
  cmd.add_option("--subpixel-bits", a.subpixel_bits, "Sub-pixel grid bits: 4, 8, 12, 16")
      ->capture_default_str();
  cmd.add_option("--cull", a.cull,
                 "none, or a comma-separated set of frustum,backface,small,occlusion")
      ->capture_default_str();
  cmd.add_option("--front-face", a.front_face, "Front-face winding in NDC: ccw or cw")
      ->capture_default_str();
  cmd.add_option("--threads", a.threads, "Worker threads (0: all hardware threads)")
      ->capture_default_str();
  cmd.add_option("--tile", a.tile_px, "Tile size in pixels")->capture_default_str();
  cmd.add_flag("--no-robust", a.no_robust, "Truth without Embree's robust mode");
  cmd.add_flag("--drop-nonfinite", a.drop_nonfinite,
               "Drop triangles with NaN/Inf vertices (counted) instead of failing");
  cmd.add_option("--stats", a.stats_path, "Write per-stage stats as JSON");
  cmd.add_option("--shading", a.shading,
                 "Image shading: none, ambient, flat, gouraud, phong (default: the scene "
                 "file's \"shading\", else flat)");
  cmd.add_option("--method", a.method,
                 "Visibility method: zbuffer, abuffer, painter, bsp, warnock, hidden-line "
                 "(default: the scene file's \"method\", else zbuffer)");
  cmd.add_option("--precision", a.precision,
                 "Depth contract of the z-buffer: fast (fp32 from the snapped vertices) or "
                 "exact (the plane in double) (default: the scene file's \"precision\", else " +
                     std::string(tessera::ToString(tessera::RenderOptions{}.precision)) + ")");
  cmd.add_option("--samples", a.samples,
                 "Samples per pixel (A-buffer: coverage bits): 1, 2, 4, 8, 16, 32, 64 "
                 "(default: the scene file's \"samples\", else 1)");
  cmd.add_flag("--no-depth-test", a.no_depth_test,
               "Disable the depth test: later triangles overwrite earlier ones");
  cmd.add_flag("--no-hiz", a.no_hiz,
               "Disable the z-buffer's per-block hierarchical depth (the frame is the "
               "same; for measuring what it saves)");
  cmd.add_option("--abuffer-budget", a.abuffer_budget,
                 "A-buffer fragment pool per tile, in fragments per pixel (default: the "
                 "scene file's \"abuffer_budget\", else " +
                     std::to_string(tessera::kDefaultABufferBudget) + ")");
  cmd.add_option("--abuffer-order", a.abuffer_order,
                 "Order in which an A-buffer sample composites its surfaces: exact (each "
                 "sample's own depth order where surfaces cross in a pixel) or zmin (one depth "
                 "per fragment, Carpenter's) (default: the scene file's \"abuffer_order\", "
                 "else exact)");
  cmd.add_flag("-q,--quiet", a.quiet, "Print only errors");
}

}  // namespace

int main(int argc, char** argv) {
  namespace cli = tessera::cli;
  CLI::App app{"tessera: a tile-based software rasterizer verified against Embree"};
  app.require_subcommand(1);

  cli::RenderArgs render;
  CLI::App* render_cmd = app.add_subcommand("render", "Rasterize a scene to PNG or EXR");
  AddCommonOptions(*render_cmd, render.common);
  render_cmd->add_option("-o,--output", render.output, "Output image (.png or .exr)")
      ->required();
  render_cmd
      ->add_option("--repeat", render.repeat,
                   "Render the frame N times with one renderer (the first fresh, the others "
                   "warm); stats give every frame's time")
      ->capture_default_str();

  cli::RenderArgs truth;
  CLI::App* truth_cmd = app.add_subcommand("truth", "Ray cast a scene with Embree");
  AddCommonOptions(*truth_cmd, truth.common);
  truth_cmd->add_option("-o,--output", truth.output, "Output image (.png or .exr)")
      ->required();

  cli::VerifyArgs verify;
  CLI::App* verify_cmd =
      app.add_subcommand("verify", "Rasterize and ray cast, compare every sample");
  AddCommonOptions(*verify_cmd, verify.common);
  verify_cmd->add_option("--json", verify.json_path, "Write the report as JSON");
  verify_cmd->add_option("--error-image", verify.error_image,
                         "Write an image colouring mismatch classes (.png or .exr)");
  verify_cmd->add_option("-o,--output", verify.output, "Also write the raster image");
  verify_cmd->add_option("--max-unexplained", verify.max_unexplained,
                         "Fail (exit 1) when more samples than this are unexplained")
      ->capture_default_str();

  std::string gen_name, gen_output;
  bool gen_list = false;
  CLI::App* gen_cmd = app.add_subcommand("gen", "Write a canonical workload mesh as PLY");
  gen_cmd->add_option("name", gen_name, "Workload name (see --list)");
  gen_cmd->add_option("-o,--output", gen_output, "Output .ply file");
  gen_cmd->add_flag("--list", gen_list, "List the workload names");

  std::string info_path;
  bool info_drop = false;
  CLI::App* info_cmd = app.add_subcommand("info", "Print mesh or scene statistics");
  info_cmd->add_option("file", info_path, "Mesh (.ply/.obj/.gltf/.glb) or scene (.json)")
      ->required();
  info_cmd->add_flag("--drop-nonfinite", info_drop, "Drop triangles with NaN/Inf vertices");

  std::string clip_output;
  CLI::App* clip_cmd =
      app.add_subcommand("clip", "Draw the 2D clipping algorithms as SVG figures");
  clip_cmd->add_option("-o,--output", clip_output, "Directory for the SVG files")->required();

  cli::ViewArgs view;
  CLI::App* view_cmd = app.add_subcommand(
      "view", "Interactive window: orbit, zoom, toggle depth test, culling, shading, depth");
  AddCommonOptions(*view_cmd, view.common);
  view_cmd->add_option("--screenshot-dir", view.screenshot_dir,
                       "Save every frame as DIR/frame-NNNNNN.png");
  view_cmd->add_option("--frames", view.frames, "Quit after N frames (0: when closed)")
      ->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? cli::kExitOk : cli::kExitBadInput;
  }

  try {
    if (*render_cmd) return cli::RunRender(render);
    if (*truth_cmd) return cli::RunTruth(truth);
    if (*verify_cmd) return cli::RunVerify(verify);
    if (*gen_cmd) return cli::RunGen(gen_name, gen_output, gen_list);
    if (*info_cmd) return cli::RunInfo(info_path, info_drop);
    if (*clip_cmd) return cli::RunClip(clip_output);
    if (*view_cmd) return cli::RunView(view);
  } catch (const tessera::Error& e) {
    std::cerr << "tessera: error: " << e.what() << "\n";
    return cli::kExitBadInput;
  } catch (const std::bad_alloc&) {
    std::cerr << "tessera: error: out of memory\n";
    return cli::kExitBadInput;
  }
  return cli::kExitOk;
}
