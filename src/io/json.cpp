// JSON output: Stats' dotted keys become nested objects (a key that is also
// a prefix keeps its value as "total"), and any JSON value is written pretty,
// with a trailing newline, through WriteFileAtomically.
#include <cerrno>
#include <cstdio>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "io/io.h"

namespace tessera::io {
namespace {

using Json = nlohmann::json;

constexpr std::string_view kWhere = "stats";
constexpr const char* kTotal = "total";

std::vector<std::string> SplitKey(const std::string& key) {
  std::vector<std::string> parts;
  std::size_t begin = 0;
  while (true) {
    const std::size_t dot = key.find('.', begin);
    parts.push_back(key.substr(begin, dot == std::string::npos ? std::string::npos : dot - begin));
    if (parts.back().empty()) Fail(kWhere, "key '" + key + "' has an empty component");
    if (dot == std::string::npos) return parts;
    begin = dot + 1;
  }
}

/// Stores `value` at the dotted `key` below `root`. Insertion order does not
/// matter: a leaf met on the way down is pushed into "total" of a new object,
/// and a leaf landing on an object goes into its "total".
void Insert(Json& root, const std::string& key, Json value) {
  const std::vector<std::string> parts = SplitKey(key);
  Json* node = &root;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    Json& child = (*node)[parts[i]];
    if (!child.is_null() && !child.is_object()) {
      if (parts[i + 1] == kTotal) Fail(kWhere, "key '" + key + "' collides with a leaf's total");
      Json leaf = std::move(child);
      child = Json::object();
      child[kTotal] = std::move(leaf);
    }
    node = &child;
  }
  Json& slot = (*node)[parts.back()];
  if (slot.is_object()) {
    if (slot.contains(kTotal)) Fail(kWhere, "key '" + key + "' collides with '" + key + ".total'");
    slot[kTotal] = std::move(value);
  } else if (!slot.is_null()) {
    Fail(kWhere, "key '" + key + "' is given twice (by counts and info, or as a total)");
  } else {
    slot = std::move(value);
  }
}

}  // namespace

nlohmann::json StatsToJson(const Stats& stats) {
  Json root = Json::object();
  for (const auto& [key, value] : stats.counts) Insert(root, key, value);
  for (const auto& [key, value] : stats.info) Insert(root, key, value);
  if (root.contains("timings_ms")) Fail(kWhere, "key 'timings_ms' is reserved for the timings");
  Json& timings = root["timings_ms"] = Json::object();
  for (const auto& [key, value] : stats.timings_ms) Insert(timings, key, value);
  return root;
}

void WriteJson(const std::filesystem::path& path, const nlohmann::json& json) {
  const std::string where = path.string();
  const std::string text =
      json.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  WriteFileAtomically(path, [&](const std::filesystem::path& tmp) {
    std::FILE* file = std::fopen(tmp.c_str(), "wb");
    if (file == nullptr) {
      Fail(where, "cannot open for writing: " +
                      std::error_code(errno, std::generic_category()).message());
    }
    const bool written = std::fwrite(text.data(), 1, text.size(), file) == text.size();
    const bool closed = std::fclose(file) == 0;
    if (!written || !closed) Fail(where, "cannot write JSON: the file could not be written");
  });
}

}  // namespace tessera::io
