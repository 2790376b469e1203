// PLY reader tests against an independent encoder written here: the three
// formats, any scalar type, odd property orders, extra elements, polygon
// fans, the writer round trip and every class of malformed file.
#include <cstring>
#include <limits>
#include <random>

#include "scene_test_util.h"

namespace tessera::scene {
namespace {

using testing::TempDir;

struct Prop {
  std::string type;            // item type
  std::string name;
  std::string count_type;      // non-empty for a list
};
struct Element {
  std::string name;
  std::vector<Prop> props;
  // One record = values in property order; a list contributes its count and
  // then its items.
  std::vector<std::vector<double>> records;
};

std::size_t TypeSize(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "double" || t == "float64") return 8;
  return 4;
}

void PutValue(std::string& out, const std::string& t, double v, bool big_endian) {
  unsigned char b[8];
  const std::size_t n = TypeSize(t);
  if (t == "float" || t == "float32") {
    const float f = static_cast<float>(v);
    std::memcpy(b, &f, 4);
  } else if (t == "double" || t == "float64") {
    std::memcpy(b, &v, 8);
  } else if (t == "char" || t == "int8" || t == "short" || t == "int16" || t == "int" ||
             t == "int32") {
    const auto i = static_cast<std::int64_t>(v);
    std::memcpy(b, &i, 8);  // little-endian host: low bytes first
  } else {
    const auto u = static_cast<std::uint64_t>(v);
    std::memcpy(b, &u, 8);
  }
  for (std::size_t k = 0; k < n; ++k) {
    out.push_back(static_cast<char>(b[big_endian ? n - 1 - k : k]));
  }
}

std::string Encode(const std::string& format, const std::vector<Element>& elements) {
  std::string out = "ply\nformat " + format + " 1.0\ncomment test file\n";
  for (const Element& e : elements) {
    out += "element " + e.name + " " + std::to_string(e.records.size()) + "\n";
    for (const Prop& p : e.props) {
      out += p.count_type.empty() ? "property " + p.type + " " + p.name + "\n"
                                  : "property list " + p.count_type + " " + p.type + " " +
                                        p.name + "\n";
    }
  }
  out += "end_header\n";
  const bool ascii = format == "ascii", big = format == "binary_big_endian";
  for (const Element& e : elements) {
    for (const std::vector<double>& r : e.records) {
      std::size_t k = 0;
      std::string line;
      for (const Prop& p : e.props) {
        std::size_t items = 1;
        if (!p.count_type.empty()) {
          items = static_cast<std::size_t>(r[k]);
          if (ascii) line += std::to_string(items) + " ";
          else PutValue(out, p.count_type, r[k], big);
          ++k;
        }
        for (std::size_t i = 0; i < items; ++i, ++k) {
          if (ascii) {
            char text[64];
            std::snprintf(text, sizeof(text), "%.17g ", r[k]);
            line += text;
          } else {
            PutValue(out, p.type, r[k], big);
          }
        }
      }
      if (ascii) out += line + "\n";
    }
  }
  return out;
}

const char* kFormats[] = {"ascii", "binary_little_endian", "binary_big_endian"};

// Five vertices of a pentagon-ish fan, one triangle, one quad, one pentagon.
struct Fixture {
  std::vector<std::array<double, 3>> positions = {
      {0.0, 0.0, 0.0}, {1.0, 0.0, 0.25}, {1.5, 1.0, -0.5}, {0.5, 2.0, 0.125}, {-0.5, 1.0, 3.0}};
  std::vector<std::vector<std::int64_t>> faces = {{0, 1, 2}, {0, 2, 3, 4}, {4, 3, 2, 1, 0}};

  std::vector<Element> Elements(const std::string& count_type = "uchar",
                                const std::string& index_type = "int") const {
    Element v{"vertex", {{"float", "x", ""}, {"float", "y", ""}, {"float", "z", ""}}, {}};
    for (const auto& p : positions) v.records.push_back({p[0], p[1], p[2]});
    Element f{"face", {{index_type, "vertex_indices", count_type}}, {}};
    for (const auto& face : faces) {
      std::vector<double> r = {static_cast<double>(face.size())};
      for (std::int64_t i : face) r.push_back(static_cast<double>(i));
      f.records.push_back(r);
    }
    return {v, f};
  }

  // The expected mesh, fans written out by hand: (v0, vi, vi+1).
  Mesh Expected() const {
    Mesh m;
    for (const auto& p : positions) {
      m.x.push_back(static_cast<float>(p[0]));
      m.y.push_back(static_cast<float>(p[1]));
      m.z.push_back(static_cast<float>(p[2]));
    }
    m.indices = {0, 1, 2, 0, 2, 3, 0, 3, 4, 4, 3, 2, 4, 2, 1, 4, 1, 0};
    return m;
  }
};

TEST(ScenePly, AsciiAndBothBinaryFormatsGiveTheSameMesh) {
  TempDir dir;
  const Fixture fixture;
  for (const char* format : kFormats) {
    const auto path = dir / (std::string(format) + ".ply");
    testing::WriteText(path, Encode(format, fixture.Elements()));
    testing::ExpectSameMesh(testing::LoadPath(path), fixture.Expected());
  }
}

TEST(ScenePly, EveryListCountAndIndexType) {
  TempDir dir;
  const Fixture fixture;
  for (const char* count : {"uchar", "uint8", "ushort", "int", "uint", "char"}) {
    for (const char* index : {"int", "uint", "short", "ushort", "uchar", "int32", "uint32"}) {
      for (const char* format : kFormats) {
        const auto path = dir / "types.ply";
        testing::WriteText(path, Encode(format, fixture.Elements(count, index)));
        SCOPED_TRACE(std::string(format) + " " + count + " " + index);
        testing::ExpectSameMesh(testing::LoadPath(path), fixture.Expected());
      }
    }
  }
}

TEST(ScenePly, DoublePositionsRoundToFloat) {
  TempDir dir;
  Element v{"vertex", {{"double", "x", ""}, {"float64", "y", ""}, {"double", "z", ""}}, {}};
  v.records = {{0.1, 1.0 / 3.0, 1e-30}, {2.0 / 3.0, -7.000000001, 12345.678901234}, {1, 2, 3}};
  Element f{"face", {{"uint", "vertex_index", "uchar"}}, {{3, 0, 1, 2}}};
  for (const char* format : kFormats) {
    const auto path = dir / "double.ply";
    testing::WriteText(path, Encode(format, {v, f}));
    const Mesh m = testing::LoadPath(path);
    ASSERT_EQ(m.num_vertices(), 3u);
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(m.x[i], static_cast<float>(v.records[i][0])) << format;
      EXPECT_EQ(m.y[i], static_cast<float>(v.records[i][1])) << format;
      EXPECT_EQ(m.z[i], static_cast<float>(v.records[i][2])) << format;
    }
  }
}

// Random layouts (fixed seed): positions and normals among extra properties
// of random types, vertex lists, extra elements before, between and after,
// extra face properties. Every format must give the positions that went in.
TEST(ScenePly, RandomLayoutsWithExtraPropertiesAndElements) {
  TempDir dir;
  std::mt19937 rng(1234);
  const std::vector<std::string> types = {"char", "uchar", "short", "ushort", "int",
                                          "uint", "float", "double", "int8",  "uint16"};
  for (int trial = 0; trial < 40; ++trial) {
    const bool normals = rng() % 2 == 0;
    std::vector<Prop> props = {{"float", "x", ""}, {"double", "y", ""}, {"float", "z", ""}};
    if (normals) props.insert(props.end(), {{"float", "nx", ""}, {"float", "ny", ""},
                                            {"double", "nz", ""}});
    const int extras = static_cast<int>(rng() % 4);
    for (int e = 0; e < extras; ++e) {
      props.push_back({types[rng() % types.size()], "extra" + std::to_string(e),
                       rng() % 3 == 0 ? "uchar" : ""});
    }
    std::shuffle(props.begin(), props.end(), rng);
    const std::size_t num_vertices = 3 + rng() % 20;
    Element vertex{"vertex", props, {}};
    std::vector<std::map<std::string, double>> truth(num_vertices);
    for (std::size_t i = 0; i < num_vertices; ++i) {
      std::vector<double> r;
      for (const Prop& p : props) {
        if (!p.count_type.empty()) {
          r.push_back(2);
          r.push_back(1);
          r.push_back(7);
          continue;
        }
        // Small integers are exact in every type, halves in float types.
        const double value = p.name.size() <= 2 ? (static_cast<int>(rng() % 201) - 100) / 8.0
                                                : static_cast<double>(rng() % 100);
        truth[i][p.name] = value;
        r.push_back(value);
      }
      vertex.records.push_back(r);
    }
    Element face{"face", {{"uchar", "flags", ""}, {"int", "vertex_indices", "uchar"},
                          {"float", "quality", ""}}, {}};
    for (std::size_t t = 0; t + 2 < num_vertices; ++t) {
      face.records.push_back({1, 3, double(t), double(t + 1), double(t + 2), 0.5});
    }
    Element before{"material", {{"uchar", "id", ""}, {"float", "shine", "ushort"}}, {{3, 2, 1, 2}}};
    Element between{"edge", {{"int", "vertex1", ""}, {"int", "vertex2", ""}}, {{0, 1}, {1, 2}}};
    for (const char* format : kFormats) {
      const auto path = dir / "random.ply";
      testing::WriteText(path, Encode(format, {before, vertex, between, face}));
      SCOPED_TRACE("trial " + std::to_string(trial) + " " + format);
      const Mesh m = testing::LoadPath(path);
      ASSERT_EQ(m.num_vertices(), num_vertices);
      ASSERT_EQ(m.num_triangles(), num_vertices - 2);
      ASSERT_EQ(m.has_normals(), normals);
      for (std::size_t i = 0; i < num_vertices; ++i) {
        EXPECT_EQ(m.x[i], truth[i]["x"]);
        EXPECT_EQ(m.y[i], truth[i]["y"]);
        EXPECT_EQ(m.z[i], truth[i]["z"]);
        if (normals) {
          EXPECT_EQ(m.nz[i], truth[i]["nz"]);
        }
      }
      EXPECT_EQ(m.indices[3 * (num_vertices - 3) + 2], num_vertices - 1);
    }
  }
}

TEST(ScenePly, WritePlyRoundTripsExactly) {
  TempDir dir;
  for (const GenerateSpec& spec : {GenerateSpec{"sphere", 500, 1}, GenerateSpec{"soup", 300, 7},
                                   GenerateSpec{"degenerate", 40, 3}}) {
    const Mesh mesh = Generate(spec);
    const auto path = dir / (spec.kind + ".ply");
    WritePly(mesh, path);
    EXPECT_TRUE(testing::ReadBytes(path).starts_with("ply\nformat binary_little_endian 1.0\n"));
    testing::ExpectSameMesh(testing::LoadPath(path), mesh);
    EXPECT_FALSE(std::filesystem::exists(path.string() + ".tmp-" + std::to_string(::getpid())));
  }
}

TEST(ScenePly, MissingFileBadMagicAndBadHeaderLines) {
  TempDir dir;
  EXPECT_ERROR(testing::LoadPath(dir / "nothing.ply"), "nothing.ply", "file not found");
  testing::WriteText(dir / "magic.ply", "plx\nformat ascii 1.0\nend_header\n");
  EXPECT_ERROR(testing::LoadPath(dir / "magic.ply"), "magic.ply", "not a PLY file");
  testing::WriteText(dir / "line.ply",
                     "ply\nformat ascii 1.0\nelement vertex 1\nproperty flot x\nend_header\n");
  EXPECT_ERROR(testing::LoadPath(dir / "line.ply"), "line.ply", "header line 4",
               "unknown property type 'flot'");
  testing::WriteText(dir / "format.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n");
  EXPECT_ERROR(testing::LoadPath(dir / "format.ply"), "format.ply", "header line 2",
               "unsupported format");
  testing::WriteText(dir / "noend.ply", "ply\nformat ascii 1.0\nelement vertex 0\n");
  EXPECT_ERROR(testing::LoadPath(dir / "noend.ply"), "noend.ply", "end_header");
  testing::WriteText(dir / "nofaces.ply", "ply\nformat ascii 1.0\nelement vertex 1\n"
                     "property float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n");
  EXPECT_ERROR(testing::LoadPath(dir / "nofaces.ply"), "nofaces.ply", "'face'");
}

TEST(ScenePly, TruncatedFilesNameTheElement) {
  TempDir dir;
  const Fixture fixture;
  for (const char* format : kFormats) {
    const std::string full = Encode(format, fixture.Elements());
    // Cut inside the last face, and inside the vertices.
    testing::WriteText(dir / "cut.ply", full.substr(0, full.size() - 3));
    EXPECT_ERROR(testing::LoadPath(dir / "cut.ply"), "cut.ply", "file ends in face 2 of 3");
    const std::size_t body = full.find("end_header\n") + 11;
    testing::WriteText(dir / "cut.ply", full.substr(0, body + 20));
    EXPECT_ERROR(testing::LoadPath(dir / "cut.ply"), "cut.ply", "file ends in vertex");
  }
}

TEST(ScenePly, WrongElementCountsAreErrors) {
  TempDir dir;
  const Fixture fixture;
  for (const char* format : kFormats) {
    std::vector<Element> elements = fixture.Elements();
    std::string text = Encode(format, elements);
    // Declare fewer faces than the body holds: data is left over.
    const std::size_t at = text.find("element face 3");
    text.replace(at, 14, "element face 2");
    testing::WriteText(dir / "counts.ply", text);
    EXPECT_ERROR(testing::LoadPath(dir / "counts.ply"), "counts.ply", "element counts");
  }
}

TEST(ScenePly, IndexOutOfRangeAndShortFaces) {
  TempDir dir;
  Fixture fixture;
  fixture.faces = {{0, 1, 2}, {0, 1, 9001}};
  for (const char* format : kFormats) {
    testing::WriteText(dir / "range.ply", Encode(format, fixture.Elements()));
    EXPECT_ERROR(testing::LoadPath(dir / "range.ply"), "range.ply",
                 "face 1 uses vertex 9001 but the file declares 5 vertices");
  }
  fixture.faces = {{0, 1, 2}, {0, 1, 2}, {-1, 1, 2}};
  testing::WriteText(dir / "negative.ply", Encode("binary_little_endian", fixture.Elements()));
  EXPECT_ERROR(testing::LoadPath(dir / "negative.ply"), "face 2 uses vertex -1");
  fixture.faces = {{0, 1, 2}, {3, 4}};
  testing::WriteText(dir / "short.ply", Encode("ascii", fixture.Elements()));
  EXPECT_ERROR(testing::LoadPath(dir / "short.ply"), "short.ply", "face 1 has 2 vertices");
}

TEST(ScenePly, AsciiParseErrorsNameTheLine) {
  TempDir dir;
  std::string text = Encode("ascii", Fixture().Elements());
  // Line 1 ply, 2 format, 3 comment, 4-7 vertex header, 8-9 face header,
  // 10 end_header: the third vertex is on line 13.
  const std::size_t at = text.find("1.5");
  text.replace(at, 3, "abc");
  testing::WriteText(dir / "garbage.ply", text);
  EXPECT_ERROR(testing::LoadPath(dir / "garbage.ply"), "garbage.ply", "line 13", "'abc'",
               "vertex 2");
}

// Every prefix and a few hundred byte-flipped copies (fixed seed) of valid
// files in each format must load or fail with a named error, never crash.
TEST(ScenePly, CorruptedFilesNeverCrash) {
  TempDir dir;
  std::mt19937 rng(99);
  for (const char* format : kFormats) {
    const std::string full = Encode(format, Fixture().Elements("uchar", "int"));
    for (std::size_t n = 0; n < full.size(); ++n) {
      testing::ExpectLoadsOrNamedError(dir / "prefix.ply", full.substr(0, n));
    }
    for (int trial = 0; trial < 300; ++trial) {
      std::string bytes = full;
      for (int k = 0; k < 3; ++k) bytes[rng() % bytes.size()] = static_cast<char>(rng() % 256);
      testing::ExpectLoadsOrNamedError(dir / "flipped.ply", bytes);
    }
  }
}

TEST(ScenePly, AsciiOverflowingNumbersAreNonFinite) {
  TempDir dir;
  std::string text = Encode("ascii", Fixture().Elements());
  text.replace(text.find("1.5"), 3, "1e999");
  testing::WriteText(dir / "overflow.ply", text);
  EXPECT_ERROR(testing::LoadPath(dir / "overflow.ply"), "overflow.ply",
               "vertex 2 has a non-finite position (inf");
}

TEST(ScenePly, HeaderDeclaringMoreThanMemoryIsRejectedBeforeAllocating) {
  TempDir dir;
  for (const char* format : kFormats) {
    // 2^40 vertices × 12 B = 12 TiB: more than any test machine has.
    testing::WriteText(dir / "huge.ply",
                       std::string("ply\nformat ") + format + " 1.0\nelement vertex 1099511627776\n"
                       "property float x\nproperty float y\nproperty float z\nelement face 1\n"
                       "property list uchar int vertex_indices\nend_header\n");
    EXPECT_ERROR(testing::LoadPath(dir / "huge.ply"), "huge.ply", "1099511627776 vertices",
                 "more than the machine's");
  }
  // Within memory but far beyond the file: a truncation, found without
  // allocating 1.2 GB first.
  testing::WriteText(dir / "lie.ply",
                     "ply\nformat binary_little_endian 1.0\nelement vertex 100000000\n"
                     "property float x\nproperty float y\nproperty float z\nelement face 1\n"
                     "property list uchar int vertex_indices\nend_header\n0123456789ab");
  EXPECT_ERROR(testing::LoadPath(dir / "lie.ply"), "lie.ply", "file ends in vertex 1 of 100000000");
}

TEST(ScenePly, NonFinitePositionsFailOrAreDropped) {
  TempDir dir;
  Fixture fixture;
  fixture.positions[3] = {std::numeric_limits<double>::quiet_NaN(), 0.0, 1.0};
  fixture.positions[4] = {0.0, std::numeric_limits<double>::infinity(), 1.0};
  for (const char* format : kFormats) {
    testing::WriteText(dir / "nan.ply", Encode(format, fixture.Elements()));
    EXPECT_ERROR(testing::LoadPath(dir / "nan.ply"), "nan.ply",
                 "vertex 3 has a non-finite position (nan, 0, 1)");
    Stats stats;
    const Mesh m = LoadMesh(dir / "nan.ply", LoadOptions{true}, stats);
    // Only the triangles whose corners avoid vertices 3 and 4 survive.
    std::size_t expected = 0;
    const Mesh all = fixture.Expected();
    for (std::size_t t = 0; t < all.num_triangles(); ++t) {
      bool ok = true;
      for (int k = 0; k < 3; ++k) ok = ok && all.indices[3 * t + k] < 3;
      expected += ok;
    }
    EXPECT_EQ(m.num_triangles(), expected);
    EXPECT_EQ(stats.counts["load.dropped_nonfinite"],
              static_cast<std::int64_t>(all.num_triangles() - expected));
    for (std::uint32_t v : m.indices) EXPECT_LT(v, 3u);
  }
}

}  // namespace
}  // namespace tessera::scene
