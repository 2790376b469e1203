// Hidden-line removal as SVG vectors: every piece of visibility::
// ComputeHiddenLines as a path segment, hidden pieces dashed grey beneath
// the visible ones in black. Coordinates are printed with at most three
// decimals in the C locale's format, so the same scene gives the same bytes;
// the file is written atomically.
#include <cstdio>
#include <fstream>
#include <string>

#include "api/api.h"
#include "visibility/visibility.h"

namespace tessera::api {

namespace {

// %.3f without trailing zeros ("12.5", "3", "-0.125"); -0 prints as 0.
std::string Number(double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%.3f", v);
  std::string s(text);
  while (s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  return s == "-0" ? "0" : s;
}

// One path of the pieces with the given visibility; a piece that starts
// where the previous one ended continues it (so dashes run on).
std::string PathData(const visibility::HiddenLines& lines, bool visible) {
  std::string d;
  bool have_end = false;
  glm::dvec2 end(0.0);
  for (const visibility::EdgePiece& p : lines.pieces) {
    if (p.visible != visible) continue;
    if (!have_end || p.a != end) {
      d += (d.empty() ? "M" : "\nM") + Number(p.a.x) + " " + Number(p.a.y);
    }
    d += " L" + Number(p.b.x) + " " + Number(p.b.y);
    end = p.b;
    have_end = true;
  }
  return d;
}

}  // namespace

void WriteHiddenLineSvg(const std::filesystem::path& path, const scene::Scene& scene,
                        const RenderOptions& options, Stats& stats) {
  if (path.extension() != ".svg") {
    Fail(path.string(), "hidden-line vectors are written as .svg");
  }
  visibility::HiddenLines lines;
  {
    ScopedTimer timer(stats, "frame");
    lines = visibility::ComputeHiddenLines(scene, options, PatternOf(options), stats);
  }
  const std::string w = std::to_string(lines.width), h = std::to_string(lines.height);
  std::string svg =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" +
      w + "\" height=\"" + h + "\" viewBox=\"0 0 " + w + " " + h + "\">\n";
  svg += "<!-- tessera hidden-line: " + std::to_string(lines.num_edges) +
         " edges; visible pieces solid, hidden pieces dashed -->\n";
  svg += "<rect width=\"" + w + "\" height=\"" + h + "\" fill=\"white\"/>\n";
  const std::string hidden = PathData(lines, false), visible = PathData(lines, true);
  if (!hidden.empty()) {
    svg +=
        "<path fill=\"none\" stroke=\"#8c8c8c\" stroke-width=\"0.75\" "
        "stroke-dasharray=\"4 3\" d=\"" +
        hidden + "\"/>\n";
  }
  if (!visible.empty()) {
    svg +=
        "<path fill=\"none\" stroke=\"black\" stroke-width=\"1.25\" stroke-linecap=\"round\" "
        "stroke-linejoin=\"round\" d=\"" +
        visible + "\"/>\n";
  }
  svg += "</svg>\n";
  WriteFileAtomically(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out.write(svg.data(), static_cast<std::streamsize>(svg.size()));
    out.close();
    if (!out) Fail(tmp.string(), "cannot write the SVG file");
  });
  stats.Add("svg.bytes", static_cast<std::int64_t>(svg.size()));
}

}  // namespace tessera::api
