// `tessera clip`: draws each of the lecture's clipping algorithms on fixed inputs as
// SVG for docs/clipping.md (input, clip window or polygon, result). Inputs are fixed
// or drawn from a seeded generator, so the figures are the same bytes on every run.
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "cli/cli.h"
#include "geometry/clip2d.h"

namespace tessera::cli {
namespace {

namespace geo = tessera::geometry;

constexpr double kPanel = 300.0;   // panel size in SVG units
constexpr double kMargin = 20.0;

// One SVG of side-by-side panels; each panel maps its world box onto kPanel x kPanel
// with y up.
class Svg {
 public:
  Svg(int panels, double world_min, double world_max)
      : panels_(panels), lo_(world_min), hi_(world_max) {}

  void Panel(int i, const std::string& title) {
    panel_ = i;
    if (!title.empty()) Text(glm::dvec2(lo_, hi_), title, 0, -6);
  }
  void Path(const std::vector<geo::Ring>& rings, const std::string& style, bool closed = true) {
    body_ << "<path style=\"" << style << "\" d=\"";
    for (const geo::Ring& r : rings) {
      for (std::size_t i = 0; i < r.size(); ++i) {
        const glm::dvec2 p = Map(r[i]);
        body_ << (i == 0 ? "M" : "L") << Num(p.x) << " " << Num(p.y) << " ";
      }
      if (closed) body_ << "Z ";
    }
    body_ << "\"/>\n";
  }
  void Line(glm::dvec2 a, glm::dvec2 b, const std::string& style) {
    Path({{a, b}}, style, false);
  }
  void Dot(glm::dvec2 p, const std::string& fill) {
    const glm::dvec2 q = Map(p);
    body_ << "<circle cx=\"" << Num(q.x) << "\" cy=\"" << Num(q.y) << "\" r=\"2.5\" fill=\""
          << fill << "\"/>\n";
  }
  void Text(glm::dvec2 at, const std::string& text, double dx = 0, double dy = 0) {
    const glm::dvec2 q = Map(at);
    body_ << "<text x=\"" << Num(q.x + dx) << "\" y=\"" << Num(q.y + dy)
          << "\" font-family=\"sans-serif\" font-size=\"12\">" << text << "</text>\n";
  }
  void Write(const std::filesystem::path& path) const {
    std::ofstream out(path, std::ios::binary);
    const double w = panels_ * (kPanel + kMargin) + kMargin, h = kPanel + 2 * kMargin + 10;
    out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << Num(w) << "\" height=\""
        << Num(h) << "\" viewBox=\"0 0 " << Num(w) << " " << Num(h) << "\">\n"
        << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
        << body_.str() << "</svg>\n";
    if (!out) Fail(path.string(), "could not write the figure");
  }

 private:
  glm::dvec2 Map(glm::dvec2 p) const {
    const double s = kPanel / (hi_ - lo_);
    return {kMargin + panel_ * (kPanel + kMargin) + (p.x - lo_) * s,
            kMargin + 10 + (hi_ - p.y) * s};
  }
  static std::string Num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", v);
    return buf;
  }

  int panels_ = 1, panel_ = 0;
  double lo_, hi_;
  std::ostringstream body_;
};

const char* kWindowStyle = "fill:#eef3ff;stroke:#3366cc;stroke-width:1.5";
const char* kInputStyle = "fill:none;stroke:#999999;stroke-width:1;stroke-dasharray:4 3";

// Uniform in [lo, hi) from the generator's raw bits (std distributions are not
// specified bit for bit across standard libraries).
double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * double(rng() >> 11) * 0x1.0p-53;
}

void SegmentFigure(const std::filesystem::path& path) {
  using Clipper = geo::SegmentClip (*)(glm::dvec2, glm::dvec2, const geo::Window&,
                                       geo::SegmentStats*);
  const Clipper clippers[3] = {geo::ClipCohenSutherland, geo::ClipLiangBarsky,
                               geo::ClipNichollLeeNicholl};
  const char* names[3] = {"Cohen-Sutherland", "Liang-Barsky", "Nicholl-Lee-Nicholl"};
  const geo::Window w{-0.5, -0.35, 0.5, 0.35};
  std::mt19937_64 rng(7);
  std::vector<std::pair<glm::dvec2, glm::dvec2>> segments;
  for (int i = 0; i < 40; ++i) {
    segments.push_back({{Uniform(rng, -1, 1), Uniform(rng, -1, 1)},
                        {Uniform(rng, -1, 1), Uniform(rng, -1, 1)}});
  }
  Svg svg(3, -1.05, 1.05);
  for (int k = 0; k < 3; ++k) {
    geo::SegmentStats stats;
    svg.Panel(k, "");
    svg.Path({{{w.x_min, w.y_min}, {w.x_max, w.y_min}, {w.x_max, w.y_max}, {w.x_min, w.y_max}}},
             kWindowStyle);
    for (const auto& [a, b] : segments) {
      svg.Line(a, b, kInputStyle);
      const geo::SegmentClip r = clippers[k](a, b, w, &stats);
      if (r.visible) svg.Line(r.p0, r.p1, "stroke:#cc3311;stroke-width:2.5");
    }
    char title[160];
    std::snprintf(title, sizeof title,
                  "%s: %" PRId64 " accepted, %" PRId64 " rejected trivially, %" PRId64
                  " intersections", names[k], stats.trivial_accept, stats.trivial_reject,
                  stats.intersections);
    svg.Panel(k, title);
  }
  svg.Write(path);
}

// A comb whose teeth cross the window: the lecture's example of ghost edges.
geo::Ring Comb() {
  return {{-0.9, 0.9}, {-0.9, -0.8}, {-0.6, -0.8}, {-0.6, 0.5}, {-0.3, 0.5}, {-0.3, -0.8},
          {0.0, -0.8}, {0.0, 0.5},   {0.3, 0.5},   {0.3, -0.8}, {0.6, -0.8}, {0.6, 0.9}};
}

void SutherlandHodgmanFigure(const std::filesystem::path& path) {
  const geo::Ring subject = Comb();
  geo::Ring clip;  // a convex heptagon
  for (int i = 0; i < 7; ++i) {
    const double t = 2.0 * M_PI * i / 7.0 + 0.3;
    clip.push_back({-0.15 + 0.75 * std::cos(t), -0.3 + 0.55 * std::sin(t)});
  }
  const char* colours[4] = {"#cc3311", "#009988", "#ee7733", "#33bbee"};
  Svg svg(2, -1.05, 1.05);
  svg.Panel(0, "Sutherland-Hodgman: one ring with ghost edges");
  svg.Path({clip}, kWindowStyle);
  svg.Path({subject}, kInputStyle);
  const geo::Ring plain = geo::ClipSutherlandHodgman(subject, clip);
  svg.Path({plain}, "fill:#cc3311;fill-opacity:0.35;stroke:#cc3311;stroke-width:2");
  svg.Panel(1, "Ghost edges removed (alpha joined to beta)");
  svg.Path({clip}, kWindowStyle);
  svg.Path({subject}, kInputStyle);
  const std::vector<geo::Ring> parts = geo::ClipSutherlandHodgmanComponents(subject, clip);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string c = colours[i % 4];
    svg.Path({parts[i]}, "fill:" + c + ";fill-opacity:0.45;stroke:" + c + ";stroke-width:2");
  }
  svg.Write(path);
}

geo::Polygon Scaled(const std::vector<geo::Ring>& rings, double scale) {
  geo::Polygon p;
  for (const geo::Ring& r : rings) {
    p.emplace_back();
    for (glm::dvec2 v : r) {
      p.back().push_back({std::llround(v.x * scale), std::llround(v.y * scale)});
    }
  }
  return p;
}

std::vector<geo::Ring> Unscaled(const geo::Polygon& p, double scale) {
  std::vector<geo::Ring> rings;
  for (const auto& r : p) {
    rings.emplace_back();
    for (glm::i64vec2 v : r) rings.back().push_back(glm::dvec2(v) / scale);
  }
  return rings;
}

void WeilerAthertonFigure(const std::filesystem::path& path) {
  constexpr double kScale = 1 << 20;  // figure units to the integer lattice
  geo::Ring star, hole;
  for (int i = 0; i < 10; ++i) {
    const double t = M_PI * i / 5.0, r = i % 2 ? 0.35 : 0.85;
    star.push_back({-0.2 + r * std::cos(t), 0.05 + r * std::sin(t)});
  }
  for (int i = 0; i < 6; ++i) {
    const double t = M_PI * i / 3.0;
    hole.push_back({-0.2 + 0.15 * std::cos(t), 0.05 + 0.15 * std::sin(t)});
  }
  const geo::Polygon a = Scaled({star, hole}, kScale);
  const geo::Polygon b = Scaled({Comb()}, kScale);
  const std::pair<geo::SetOperation, const char*> ops[4] = {
      {geo::SetOperation::kIntersection, "A and B"}, {geo::SetOperation::kUnion, "A or B"},
      {geo::SetOperation::kDifference, "A minus B"}, {geo::SetOperation::kXor, "A xor B"}};
  Svg svg(4, -1.05, 1.05);
  for (int k = 0; k < 4; ++k) {
    svg.Panel(k, std::string("Weiler-Atherton: ") + ops[k].second);
    std::vector<geo::Ring> result;
    for (const geo::Ring& r : geo::ClipWeilerAtherton(a, b, ops[k].first, "figure")) {
      result.emplace_back();
      for (glm::dvec2 v : r) result.back().push_back(v / kScale);
    }
    svg.Path(result, "fill:#cc3311;fill-opacity:0.45;fill-rule:evenodd;stroke:#cc3311;"
                     "stroke-width:2");
    svg.Path(Unscaled(a, kScale), "fill:none;stroke:#3366cc;stroke-width:1");
    svg.Path(Unscaled(b, kScale), "fill:none;stroke:#ee7733;stroke-width:1");
  }
  svg.Write(path);
}

}  // namespace

int RunClip(const std::string& output_dir) {
  const std::filesystem::path dir(output_dir);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) Fail(output_dir, "cannot create the directory: " + ec.message());
  SegmentFigure(dir / "clip-segments.svg");
  SutherlandHodgmanFigure(dir / "clip-sutherland-hodgman.svg");
  WeilerAthertonFigure(dir / "clip-weiler-atherton.svg");
  std::printf("wrote clip-segments.svg, clip-sutherland-hodgman.svg, "
              "clip-weiler-atherton.svg to %s\n", output_dir.c_str());
  return kExitOk;
}

}  // namespace tessera::cli
