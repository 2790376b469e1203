// PLY header parsing: magic, format line, element and property declarations
// up to end_header, and resolving the vertex/face layout the body readers
// use. Every header error names the file and the header line number.
#include <charconv>
#include <string_view>

#include "core/core.h"
#include "scene/detail/ply.h"

namespace tessera::scene::detail {
namespace {

struct TypeName {
  std::string_view name;
  PlyType type;
};
// Both the original PLY names and the sized aliases that newer writers emit.
constexpr TypeName kTypeNames[] = {
    {"char", PlyType::kInt8},      {"int8", PlyType::kInt8},     {"uchar", PlyType::kUint8},
    {"uint8", PlyType::kUint8},    {"short", PlyType::kInt16},   {"int16", PlyType::kInt16},
    {"ushort", PlyType::kUint16},  {"uint16", PlyType::kUint16}, {"int", PlyType::kInt32},
    {"int32", PlyType::kInt32},    {"uint", PlyType::kUint32},   {"uint32", PlyType::kUint32},
    {"float", PlyType::kFloat32},  {"float32", PlyType::kFloat32},
    {"double", PlyType::kFloat64}, {"float64", PlyType::kFloat64}};

bool ParseType(std::string_view word, PlyType& type) {
  for (const TypeName& t : kTypeNames) {
    if (word == t.name) {
      type = t.type;
      return true;
    }
  }
  return false;
}

std::vector<std::string_view> SplitWords(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

class HeaderParser {
 public:
  HeaderParser(const std::string& where) : where_(where) {}

  [[noreturn]] void LineError(const std::string& what) const {
    Fail(where_, "header line " + std::to_string(line_number_) + ": " + what);
  }

  // Returns true at end_header.
  bool ParseLine(std::string_view line, PlyHeader& header) {
    const std::vector<std::string_view> words = SplitWords(line);
    if (words.empty()) return false;
    const std::string_view key = words[0];
    if (key == "comment" || key == "obj_info") return false;
    if (key == "end_header") {
      if (words.size() != 1) LineError("unexpected text after end_header");
      if (!seen_format_) LineError("end_header before any format line");
      return true;
    }
    if (key == "format") {
      ParseFormat(words, header);
    } else if (key == "element") {
      ParseElement(words, header);
    } else if (key == "property") {
      ParseProperty(words, header);
    } else {
      LineError("unknown keyword '" + std::string(key) + "'");
    }
    return false;
  }

  int line_number_ = 1;

 private:
  void ParseFormat(const std::vector<std::string_view>& words, PlyHeader& header) {
    if (seen_format_) LineError("a second format line");
    if (words.size() != 3) LineError("expected 'format <ascii|binary_...> 1.0'");
    if (words[1] == "ascii") {
      header.format = PlyFormat::kAscii;
    } else if (words[1] == "binary_little_endian") {
      header.format = PlyFormat::kBinaryLittleEndian;
    } else if (words[1] == "binary_big_endian") {
      header.format = PlyFormat::kBinaryBigEndian;
    } else {
      LineError("unsupported format '" + std::string(words[1]) +
                "' (expected ascii, binary_little_endian or binary_big_endian)");
    }
    if (words[2] != "1.0" && words[2] != "1") {
      LineError("unsupported version '" + std::string(words[2]) + "' (expected 1.0)");
    }
    seen_format_ = true;
  }

  void ParseElement(const std::vector<std::string_view>& words, PlyHeader& header) {
    if (!seen_format_) LineError("element before the format line");
    if (words.size() != 3) LineError("expected 'element <name> <count>'");
    PlyElement element;
    element.name = std::string(words[1]);
    element.header_line = line_number_;
    const std::string_view count = words[2];
    const auto [end, ec] = std::from_chars(count.data(), count.data() + count.size(),
                                           element.count);
    if (ec != std::errc() || end != count.data() + count.size()) {
      LineError("element count '" + std::string(count) + "' is not a non-negative integer");
    }
    for (const PlyElement& other : header.elements) {
      if (other.name == element.name) LineError("element '" + element.name + "' declared twice");
    }
    header.elements.push_back(std::move(element));
  }

  void ParseProperty(const std::vector<std::string_view>& words, PlyHeader& header) {
    if (header.elements.empty()) LineError("property before any element");
    PlyProperty property;
    if (words.size() >= 2 && words[1] == "list") {
      if (words.size() != 5) LineError("expected 'property list <count type> <type> <name>'");
      if (!ParseType(words[2], property.count_type)) BadType(words[2]);
      if (!ParseType(words[3], property.type)) BadType(words[3]);
      if (!PlyTypeIsInteger(property.count_type)) {
        LineError("list count type '" + std::string(words[2]) + "' is not an integer type");
      }
      property.is_list = true;
      property.name = std::string(words[4]);
    } else {
      if (words.size() != 3) LineError("expected 'property <type> <name>'");
      if (!ParseType(words[1], property.type)) BadType(words[1]);
      property.name = std::string(words[2]);
    }
    PlyElement& element = header.elements.back();
    if (element.Find(property.name) >= 0) {
      LineError("property '" + property.name + "' declared twice in element '" + element.name +
                "'");
    }
    element.properties.push_back(std::move(property));
  }

  [[noreturn]] void BadType(std::string_view word) const {
    LineError("unknown property type '" + std::string(word) +
              "' (expected char, uchar, short, ushort, int, uint, float, double or int8..float64)");
  }

  const std::string& where_;
  bool seen_format_ = false;
};

}  // namespace

std::size_t PlyTypeSize(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUint8: return 1;
    case PlyType::kInt16:
    case PlyType::kUint16: return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 0;
}

bool PlyTypeIsInteger(PlyType type) {
  return type != PlyType::kFloat32 && type != PlyType::kFloat64;
}

int PlyElement::Find(const std::string& property_name) const {
  for (std::size_t i = 0; i < properties.size(); ++i) {
    if (properties[i].name == property_name) return static_cast<int>(i);
  }
  return -1;
}

bool PlyElement::FixedSize() const {
  for (const PlyProperty& p : properties) {
    if (p.is_list) return false;
  }
  return true;
}

std::size_t PlyElement::MinRecordBytes() const {
  std::size_t bytes = 0;
  for (const PlyProperty& p : properties) bytes += PlyTypeSize(p.is_list ? p.count_type : p.type);
  return bytes;
}

PlyHeader ParsePlyHeader(const unsigned char* data, std::size_t size, const std::string& where) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  if (!(text.starts_with("ply\n") || text.starts_with("ply\r\n"))) {
    Fail(where, "not a PLY file (the first line is not 'ply')");
  }
  PlyHeader header;
  HeaderParser parser(where);
  std::size_t pos = text.find('\n') + 1;
  while (true) {
    ++parser.line_number_;
    const std::size_t newline = text.find('\n', pos);
    if (newline == std::string_view::npos) Fail(where, "the header has no end_header line");
    std::string_view line = text.substr(pos, newline - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = newline + 1;
    if (parser.ParseLine(line, header)) break;
  }
  header.body_offset = pos;
  header.body_line = parser.line_number_ + 1;
  return header;
}

PlyLayout ResolvePlyLayout(const PlyHeader& header, const std::string& where) {
  constexpr const char* kFieldNames[kNumPlyFields] = {"x", "y", "z", "nx", "ny", "nz"};
  PlyLayout layout;
  for (const PlyElement& e : header.elements) {
    if (e.name == "vertex") layout.vertex = &e;
    if (e.name == "face") layout.face = &e;
  }
  if (layout.vertex == nullptr) Fail(where, "the header declares no 'vertex' element");
  if (layout.face == nullptr) {
    Fail(where, "the header declares no 'face' element (point clouds are not supported)");
  }
  for (int f = 0; f < kNumPlyFields; ++f) {
    layout.field[f] = layout.vertex->Find(kFieldNames[f]);
    if (layout.field[f] >= 0 && layout.vertex->properties[layout.field[f]].is_list) {
      Fail(where, std::string("vertex property '") + kFieldNames[f] + "' is a list");
    }
  }
  for (int f = 0; f < 3; ++f) {
    if (layout.field[f] < 0) {
      Fail(where, std::string("the vertex element has no '") + kFieldNames[f] + "' property");
    }
  }
  const int normals = (layout.field[3] >= 0) + (layout.field[4] >= 0) + (layout.field[5] >= 0);
  if (normals != 0 && normals != 3) {
    Fail(where, "the vertex element has some of nx, ny, nz but not all three");
  }
  layout.num_fields = normals == 3 ? 6 : 3;
  layout.index_list = layout.face->Find("vertex_indices");
  if (layout.index_list < 0) layout.index_list = layout.face->Find("vertex_index");
  if (layout.index_list < 0 || !layout.face->properties[layout.index_list].is_list) {
    Fail(where, "the face element has no list property 'vertex_indices' or 'vertex_index'");
  }
  if (!PlyTypeIsInteger(layout.face->properties[layout.index_list].type)) {
    Fail(where, "the face index list has a floating-point item type");
  }
  return layout;
}

std::vector<float>& PlyFieldArray(Mesh& mesh, int field) {
  std::vector<float>* arrays[kNumPlyFields] = {&mesh.x, &mesh.y, &mesh.z,
                                               &mesh.nx, &mesh.ny, &mesh.nz};
  return *arrays[field];
}

void PlyTruncated(const std::string& where, const PlyElement& e, std::uint64_t i) {
  Fail(where, "file ends in " + e.name + " " + std::to_string(i) + " of " +
                  std::to_string(e.count));
}

void FaceSink::CheckCount(std::uint64_t face, std::int64_t count) const {
  if (count < 3) {
    Fail(where_, "face " + std::to_string(face) + " has " + std::to_string(count) +
                     " vertices (a face needs at least 3)");
  }
}

std::uint32_t FaceSink::Checked(std::uint64_t face, std::int64_t v) const {
  if (v < 0 || static_cast<std::uint64_t>(v) >= num_vertices_) {
    Fail(where_, "face " + std::to_string(face) + " uses vertex " + std::to_string(v) +
                     " but the file declares " + std::to_string(num_vertices_) + " vertices");
  }
  return static_cast<std::uint32_t>(v);
}

void FaceSink::Polygon(std::uint64_t face, const std::int64_t* v, std::size_t count) {
  const std::uint32_t first = Checked(face, v[0]);
  std::uint32_t prev = Checked(face, v[1]);
  for (std::size_t i = 2; i < count; ++i) {
    const std::uint32_t next = Checked(face, v[i]);
    mesh_.indices.insert(mesh_.indices.end(), {first, prev, next});
    prev = next;
  }
}

}  // namespace tessera::scene::detail
