// StatsToJson nesting (the documented example, leaf-and-prefix "total",
// random keys found again by walking their path, collisions) and WriteJson's
// layout.
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "io/io.h"
#include "io/scratch_dir.h"

namespace tessera::io {
namespace {

using nlohmann::json;
using testing::ScratchDir;

TEST(Io, StatsNestDottedKeys) {
  Stats stats;
  stats.counts["triangles.culled.backface"] = 3;
  stats.counts["triangles.culled.frustum"] = 4;
  stats.counts["samples"] = 9;
  stats.info["isa"] = "scalar";
  stats.info["options.depth"] = "u24";
  stats.timings_ms["frame"] = 12.5;
  stats.timings_ms["raster.vertex"] = 1.25;
  const json expected = {
      {"triangles", {{"culled", {{"backface", 3}, {"frustum", 4}}}}},
      {"samples", 9},
      {"isa", "scalar"},
      {"options", {{"depth", "u24"}}},
      {"timings_ms", {{"frame", 12.5}, {"raster", {{"vertex", 1.25}}}}}};
  EXPECT_EQ(StatsToJson(stats), expected);
  EXPECT_EQ(StatsToJson(Stats{}), (json{{"timings_ms", json::object()}}));
}

TEST(Io, StatsLeafThatIsAlsoAPrefixBecomesTotal) {
  Stats stats;
  stats.counts["a"] = 1;
  stats.counts["a.b"] = 2;
  stats.counts["a.b.c"] = 3;
  stats.counts["a.d.e"] = 4;
  stats.timings_ms["tile"] = 7.0;
  stats.timings_ms["tile.depth"] = 2.0;
  const json expected = {
      {"a", {{"total", 1}, {"b", {{"total", 2}, {"c", 3}}}, {"d", {{"e", 4}}}}},
      {"timings_ms", {{"tile", {{"total", 7.0}, {"depth", 2.0}}}}}};
  EXPECT_EQ(StatsToJson(stats), expected);
}

/// The value stored for `key`: follow the dotted path, then "total" if the
/// key is also a prefix.
const json* Find(const json& root, const std::string& key) {
  const json* node = &root;
  std::size_t begin = 0;
  while (true) {
    const std::size_t dot = key.find('.', begin);
    const std::string part = key.substr(begin, dot == std::string::npos ? dot : dot - begin);
    if (!node->is_object() || !node->contains(part)) return nullptr;
    node = &(*node)[part];
    if (dot == std::string::npos) break;
    begin = dot + 1;
  }
  if (node->is_object()) return node->contains("total") ? &(*node)["total"] : nullptr;
  return node;
}

std::size_t CountLeaves(const json& node) {
  if (!node.is_object()) return 1;
  std::size_t n = 0;
  for (const auto& item : node.items()) n += CountLeaves(item.value());
  return n;
}

TEST(Io, StatsEveryRandomKeyIsFoundAgainAndNothingElse) {
  std::mt19937 rng(3);
  const char* const words[] = {"raster", "tile", "bin", "cull", "x", "depth"};
  std::uniform_int_distribution<int> word(0, 5), length(1, 4);
  for (int trial = 0; trial < 50; ++trial) {
    Stats stats;
    for (int k = 0; k < 20; ++k) {
      std::string key = words[word(rng)];
      for (int n = length(rng); n > 1; --n) key += std::string(".") + words[word(rng)];
      stats.counts[key] = static_cast<std::int64_t>(rng());
      stats.timings_ms[key] = rng() * 0.5;
    }
    const json out = StatsToJson(stats);
    for (const auto& [key, value] : stats.counts) {
      const json* found = Find(out, key);
      ASSERT_NE(found, nullptr) << key;
      EXPECT_EQ(found->get<std::int64_t>(), value) << key;
    }
    for (const auto& [key, value] : stats.timings_ms) {
      const json* found = Find(out["timings_ms"], key);
      ASSERT_NE(found, nullptr) << key;
      EXPECT_EQ(found->get<double>(), value) << key;
    }
    EXPECT_EQ(CountLeaves(out), stats.counts.size() + stats.timings_ms.size());
  }
}

TEST(Io, StatsRejectCollidingAndMalformedKeys) {
  const auto expect_error = [](const Stats& stats, const std::string& what) {
    try {
      StatsToJson(stats);
      ADD_FAILURE() << "expected an Error for " << what;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("stats"), std::string::npos) << e.what();
    }
  };
  Stats total;
  total.counts["a"] = 1;
  total.counts["a.total"] = 2;
  expect_error(total, "a and a.total");
  Stats twice;
  twice.counts["isa"] = 1;
  twice.info["isa"] = "avx2";
  expect_error(twice, "a count and an info string with one name");
  Stats reserved;
  reserved.info["timings_ms.frame"] = "fast";
  expect_error(reserved, "a key under timings_ms");
  for (const char* key : {"", "a..b", ".a", "a."}) {
    Stats empty_part;
    empty_part.counts[key] = 1;
    expect_error(empty_part, std::string("key '") + key + "'");
  }
}

TEST(Io, WriteJsonIsPrettyWithATrailingNewline) {
  ScratchDir dir;
  const json value = {{"b", {{"c", 1}}}, {"a", "text"}, {"bad", "\xff"}};
  WriteJson(dir / "stats.json", value);
  std::ifstream in(dir / "stats.json", std::ios::binary);
  const std::string text(std::istreambuf_iterator<char>(in), {});
  EXPECT_EQ(text,
            "{\n  \"a\": \"text\",\n  \"b\": {\n    \"c\": 1\n  },\n"
            "  \"bad\": \"\xEF\xBF\xBD\"\n}\n");
  EXPECT_EQ(dir.List(), std::vector<std::string>{"stats.json"});
}

}  // namespace
}  // namespace tessera::io
