// The scene file (docs/scene-format.md): strict JSON parsing into a Scene.
// Every key is checked against an allowed set (easy to extend: add a name to
// the table and a branch to the parser), every value against its type, and
// every message names the scene file and the key path ("meshes[1].material").
#include <climits>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include <nlohmann/json.hpp>

#include "scene/detail/generate.h"
#include "scene/detail/loaders.h"
#include "scene/scene.h"

namespace tessera::scene {
namespace {

using Json = nlohmann::json;
using Keys = std::vector<std::string>;

const Keys kTopKeys = {"camera",  "image",          "meshes",       "lights",
                       "ambient", "shading",        "method",       "precision",
                       "samples", "abuffer_budget", "abuffer_order"};
const Keys kCameraKeys = {"eye", "target", "up", "fov_y_deg", "near", "far"};
const Keys kImageKeys = {"width", "height"};
const Keys kMeshKeys = {"file", "generate", "matrix", "material"};
const Keys kGenerateKeys = {"kind", "triangles", "seed"};
const Keys kMaterialKeys = {"color", "opacity", "ka", "kd", "ks", "shininess"};
const Keys kLightKeys = {"type", "space", "direction", "position", "color", "intensity"};
// The names shade::ParseShading accepts; shade/ sits above scene/, so the list
// is repeated here and a shade test checks that the two agree.
const Keys kShadingNames = {"none", "ambient", "flat", "gouraud", "phong"};
// The names core's ParseMethod accepts, for the message.
const Keys kMethodNames = {"zbuffer", "abuffer", "painter", "bsp", "warnock", "hidden-line"};
// The A-buffer's budget range (raster's RasterizeABuffer validates the same).
constexpr std::int64_t kMaxABufferBudget = 1024;

std::string Join(const Keys& keys) {
  std::string out;
  for (const std::string& k : keys) out += (out.empty() ? "" : ", ") + k;
  return out;
}

class SceneParser {
 public:
  SceneParser(std::string where, const LoadOptions& options, Stats& stats)
      : where_(std::move(where)), options_(options), stats_(stats) {}

  [[noreturn]] void Error(const std::string& what) const { Fail(where_, what); }

  // path "" is the top level; members are "path.key".
  void CheckObject(const Json& j, const std::string& path, const Keys& allowed) const {
    if (!j.is_object()) Error((path.empty() ? "the scene" : path) + " must be an object");
    for (const auto& [key, value] : j.items()) {
      if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
      Error("unknown key '" + key + "' " + (path.empty() ? "at the top level" : "in " + path) +
            " (expected " + Join(allowed) + ")");
    }
  }

  static std::string Member(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

  double Number(const Json& j, const std::string& path) const {
    if (!j.is_number()) Error(path + " must be a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) Error(path + " must be a finite number");
    return v;
  }

  std::int64_t Integer(const Json& j, const std::string& path) const {
    if (j.is_number_integer()) {
      if (j.is_number_unsigned() && j.get<std::uint64_t>() > std::uint64_t{INT64_MAX}) {
        Error(path + " is too large");
      }
      return j.get<std::int64_t>();
    }
    // Accept integral reals such as 1e6 for counts.
    const double v = j.is_number() ? j.get<double>() : 0.5;
    if (!std::isfinite(v) || std::floor(v) != v || std::fabs(v) > 9.0e18) {
      Error(path + " must be an integer");
    }
    return static_cast<std::int64_t>(v);
  }

  glm::dvec3 Vec3(const Json& j, const std::string& path) const {
    if (!j.is_array() || j.size() != 3) Error(path + " must be an array of 3 numbers");
    return {Number(j[0], path + "[0]"), Number(j[1], path + "[1]"), Number(j[2], path + "[2]")};
  }

  void ParseCamera(const Json& j, Camera& camera) const {
    CheckObject(j, "camera", kCameraKeys);
    if (j.contains("eye")) camera.eye = Vec3(j["eye"], "camera.eye");
    if (j.contains("target")) camera.target = Vec3(j["target"], "camera.target");
    if (j.contains("up")) camera.up = Vec3(j["up"], "camera.up");
    if (j.contains("fov_y_deg")) camera.fov_y_deg = Number(j["fov_y_deg"], "camera.fov_y_deg");
    if (j.contains("near")) camera.near = Number(j["near"], "camera.near");
    if (j.contains("far")) camera.far = Number(j["far"], "camera.far");
  }

  int ImageSize(const Json& j, const std::string& path) const {
    const std::int64_t v = Integer(j, path);
    if (v <= 0 || v > 65536) Error(path + " must be in 1..65536 (got " + std::to_string(v) + ")");
    return static_cast<int>(v);
  }

  glm::dmat4 Matrix(const Json& j, const std::string& path) const {
    if (!j.is_array() || j.size() != 16) Error(path + " must be an array of 16 numbers");
    // The file is row-major (translation in elements 3, 7, 11); GLM is
    // column-major, m[column][row].
    glm::dmat4 m(0.0);
    for (int i = 0; i < 16; ++i) {
      m[i % 4][i / 4] = Number(j[i], path + "[" + std::to_string(i) + "]");
    }
    if (m[0][3] != 0.0 || m[1][3] != 0.0 || m[2][3] != 0.0 || m[3][3] != 1.0) {
      Error(path + " must be affine: its last row (elements 12..15) must be 0 0 0 1");
    }
    return m;
  }

  Material ParseMaterial(const Json& j, const std::string& path) const {
    CheckObject(j, path, kMaterialKeys);
    Material material;
    if (j.contains("color")) material.color = glm::vec3(Color(j["color"], path + ".color"));
    if (j.contains("opacity")) {
      const double a = Number(j["opacity"], path + ".opacity");
      if (a < 0.0 || a > 1.0) Error(path + ".opacity must be in [0, 1]");
      material.opacity = static_cast<float>(a);
    }
    float* coefficients[] = {&material.ka, &material.kd, &material.ks, &material.shininess};
    const char* names[] = {"ka", "kd", "ks", "shininess"};
    for (int k = 0; k < 4; ++k) {
      if (!j.contains(names[k])) continue;
      const double v = NonNegative(j[names[k]], path + "." + names[k]);
      // float's range, so the stored coefficient stays finite.
      if (v > 1e30) Error(path + "." + names[k] + " must be at most 1e30");
      *coefficients[k] = static_cast<float>(v);
    }
    return material;
  }

  /// A number >= 0 (reflection coefficients, exponents, intensities).
  double NonNegative(const Json& j, const std::string& path) const {
    const double v = Number(j, path);
    if (v < 0.0) Error(path + " must not be negative");
    return v;
  }

  glm::dvec3 Color(const Json& j, const std::string& path) const {
    const glm::dvec3 c = Vec3(j, path);
    if (c.x < 0 || c.y < 0 || c.z < 0) Error(path + " must not be negative");
    return c;
  }

  std::string Choice(const Json& j, const std::string& path, const Keys& names) const {
    if (!j.is_string() || std::find(names.begin(), names.end(), j.get<std::string>()) ==
                              names.end()) {
      Error(path + " must be one of " + Join(names) +
            (j.is_string() ? " (got '" + j.get<std::string>() + "')" : ""));
    }
    return j.get<std::string>();
  }

  Light ParseLight(const Json& j, const std::string& path) const {
    CheckObject(j, path, kLightKeys);
    Light light;
    if (!j.contains("type")) Error(path + " needs a 'type' (directional, point)");
    const bool point = Choice(j["type"], path + ".type", {"directional", "point"}) == "point";
    light.kind = point ? Light::Kind::kPoint : Light::Kind::kDirectional;
    if (j.contains("space")) {
      const bool camera = Choice(j["space"], path + ".space", {"world", "camera"}) == "camera";
      light.space = camera ? Light::Space::kCamera : Light::Space::kWorld;
    }
    const char* needed = point ? "position" : "direction";
    const char* other = point ? "direction" : "position";
    if (!j.contains(needed)) Error(path + " needs a '" + needed + "'");
    if (j.contains(other)) Error(path + ": a " + std::string(point ? "point" : "directional") +
                                 " light has no '" + other + "'");
    if (point) {
      light.position = Vec3(j["position"], path + ".position");
    } else {
      light.direction = Vec3(j["direction"], path + ".direction");
      if (light.direction == glm::dvec3(0.0)) Error(path + ".direction must not be zero");
    }
    if (j.contains("color")) light.color = Color(j["color"], path + ".color");
    if (j.contains("intensity")) light.intensity = NonNegative(j["intensity"], path + ".intensity");
    return light;
  }

  void ParseLighting(const Json& root, Scene& scene) const {
    if (root.contains("lights")) {
      if (!root["lights"].is_array()) Error("lights must be an array");
      scene.lights.clear();
      for (std::size_t i = 0; i < root["lights"].size(); ++i) {
        scene.lights.push_back(
            ParseLight(root["lights"][i], "lights[" + std::to_string(i) + "]"));
      }
    }
    if (root.contains("ambient")) scene.ambient = Color(root["ambient"], "ambient");
    if (root.contains("shading")) scene.shading = Choice(root["shading"], "shading", kShadingNames);
  }

  // "method", "precision", "samples", "abuffer_budget", "abuffer_order":
  // rendering defaults that the
  // command line overrides (docs/scene-format.md).
  void ParseRendering(const Json& root, Scene& scene) const {
    if (root.contains("method")) {
      scene.method = ParseMethod(Choice(root["method"], "method", kMethodNames));
    }
    if (root.contains("precision")) {
      scene.precision = ParsePrecision(Choice(root["precision"], "precision", {"fast", "exact"}));
    }
    if (root.contains("samples")) {
      const std::int64_t n = Integer(root["samples"], "samples");
      if (n < 1 || n > 64 || !SamplePattern::Standard(static_cast<int>(n))) {
        Error("samples is " + std::to_string(n) + "; use 1, 2, 4, 8, 16, 32 or 64");
      }
      scene.samples = static_cast<int>(n);
    }
    if (root.contains("abuffer_budget")) {
      const std::int64_t n = Integer(root["abuffer_budget"], "abuffer_budget");
      if (n < 1 || n > kMaxABufferBudget) {
        Error("abuffer_budget is " + std::to_string(n) + "; use 1.." +
              std::to_string(kMaxABufferBudget) + " fragments per pixel");
      }
      scene.abuffer_budget = static_cast<int>(n);
    }
    if (root.contains("abuffer_order")) {
      scene.abuffer_order =
          ParseABufferOrder(Choice(root["abuffer_order"], "abuffer_order", {"exact", "zmin"}));
    }
  }

  GenerateSpec ParseGenerate(const Json& j, const std::string& path) const {
    CheckObject(j, path, kGenerateKeys);
    GenerateSpec spec;
    if (!j.contains("kind")) Error(path + " needs a 'kind' (" + detail::GenerateKindList() + ")");
    if (!j["kind"].is_string()) Error(path + ".kind must be a string");
    spec.kind = j["kind"].get<std::string>();
    if (j.contains("triangles")) spec.triangles = Integer(j["triangles"], path + ".triangles");
    if (j.contains("seed")) {
      const std::int64_t seed = Integer(j["seed"], path + ".seed");
      if (seed < 0) Error(path + ".seed must not be negative");
      spec.seed = static_cast<std::uint64_t>(seed);
    }
    return detail::NormalizeSpec(spec, where_ + ": " + path);
  }

  // Meshes are shared between entries with the same file (canonical path)
  // or the same normalized generate spec.
  std::uint32_t ParseMeshSource(const Json& j, const std::string& path, Scene& scene) {
    const bool has_file = j.contains("file"), has_generate = j.contains("generate");
    if (has_file == has_generate) Error(path + " needs exactly one of 'file' and 'generate'");
    std::string key;
    GenerateSpec spec;
    std::filesystem::path file;
    if (has_file) {
      if (!j["file"].is_string() || j["file"].get<std::string>().empty()) {
        Error(path + ".file must be a non-empty string");
      }
      file = (scene.source.parent_path() / j["file"].get<std::string>()).lexically_normal();
      std::error_code ec;
      const std::filesystem::path canonical = std::filesystem::weakly_canonical(file, ec);
      key = "file:" + (ec ? file.string() : canonical.string());
    } else {
      spec = ParseGenerate(j["generate"], path + ".generate");
      key = "generate:" + spec.kind + ":" + std::to_string(spec.triangles) + ":" +
            std::to_string(spec.seed);
    }
    const auto found = mesh_of_.find(key);
    if (found != mesh_of_.end()) return found->second;
    if (has_file) {
      try {
        scene.meshes.push_back(LoadMesh(file, options_, stats_));
      } catch (const tessera::Error& e) {
        Error(path + ".file: " + e.what());
      }
    } else {
      ScopedTimer timer(stats_, "load");
      scene.meshes.push_back(Generate(spec));
      stats_.Add("load.vertices", static_cast<std::int64_t>(scene.meshes.back().num_vertices()));
      stats_.Add("load.triangles", static_cast<std::int64_t>(scene.meshes.back().num_triangles()));
    }
    const auto index = static_cast<std::uint32_t>(scene.meshes.size() - 1);
    mesh_of_.emplace(key, index);
    return index;
  }

  void ParseMeshes(const Json& j, Scene& scene) {
    if (!j.is_array()) Error("meshes must be an array");
    if (j.empty()) Error("scene has no meshes");
    for (std::size_t i = 0; i < j.size(); ++i) {
      const std::string path = "meshes[" + std::to_string(i) + "]";
      CheckObject(j[i], path, kMeshKeys);
      Instance instance;
      // Matrix and material first: cheap checks before a mesh is loaded.
      if (j[i].contains("matrix")) instance.model = Matrix(j[i]["matrix"], path + ".matrix");
      if (j[i].contains("material")) {
        instance.material = ParseMaterial(j[i]["material"], path + ".material");
      }
      instance.mesh = ParseMeshSource(j[i], path, scene);
      scene.instances.push_back(instance);
    }
  }

  Scene Parse(const Json& root, const std::filesystem::path& source) {
    CheckObject(root, "", kTopKeys);
    Scene scene;
    scene.source = source;
    if (root.contains("camera")) ParseCamera(root["camera"], scene.camera);
    if (root.contains("image")) {
      const Json& image = root["image"];
      CheckObject(image, "image", kImageKeys);
      if (image.contains("width")) scene.width = ImageSize(image["width"], "image.width");
      if (image.contains("height")) scene.height = ImageSize(image["height"], "image.height");
    }
    ValidateCamera(scene.camera, scene.width, scene.height, where_);
    ParseLighting(root, scene);
    ParseRendering(root, scene);
    if (!root.contains("meshes")) Error("missing required key 'meshes'");
    ParseMeshes(root["meshes"], scene);
    stats_.Add("load.meshes", static_cast<std::int64_t>(scene.meshes.size()));
    stats_.Add("load.instances", static_cast<std::int64_t>(scene.instances.size()));
    return scene;
  }

 private:
  std::string where_;
  const LoadOptions& options_;
  Stats& stats_;
  std::map<std::string, std::uint32_t> mesh_of_;
};

Json ParseJson(const std::string& text, const std::string& where) {
  // nlohmann keeps the last of duplicate keys silently; a callback sees every
  // key as it is read, so duplicates become errors.
  std::vector<std::set<std::string>> open_objects;
  auto callback = [&](int, Json::parse_event_t event, Json& parsed) {
    if (event == Json::parse_event_t::object_start) open_objects.emplace_back();
    if (event == Json::parse_event_t::object_end && !open_objects.empty()) open_objects.pop_back();
    if (event == Json::parse_event_t::key && !open_objects.empty() &&
        !open_objects.back().insert(parsed.get<std::string>()).second) {
      Fail(where, "duplicate key '" + parsed.get<std::string>() + "'");
    }
    return true;
  };
  try {
    return Json::parse(text, callback);
  } catch (const Json::exception& e) {
    // what() is "[json.exception.parse_error.101] parse error at line L, column C: ..."
    // (or out_of_range.406 for a number such as 1e999 that overflows a double).
    std::string message = e.what();
    const std::size_t bracket = message.find("] ");
    if (bracket != std::string::npos) message = message.substr(bracket + 2);
    Fail(where, "invalid JSON: " + message);
  }
}

}  // namespace

Scene LoadScene(const std::filesystem::path& path, const LoadOptions& options, Stats& stats) {
  const std::string where = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    Fail(where, std::filesystem::exists(path) ? "cannot read the scene file" : "file not found");
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  const Json root = ParseJson(buffer.str(), where);
  SceneParser parser(where, options, stats);
  return parser.Parse(root, path);
}

}  // namespace tessera::scene
