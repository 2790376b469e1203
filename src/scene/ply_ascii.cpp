// PLY ascii bodies: whitespace-separated tokens, one record per line by
// convention (not required). Errors name the 1-based file line and the
// 0-based element number; reservations are capped by the body size so a
// header that lies about its counts cannot make us allocate.
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <string_view>

#include "scene/detail/ply.h"

namespace tessera::scene::detail {
namespace {

class AsciiReader {
 public:
  AsciiReader(const char* begin, const char* end, int line, const std::string& where)
      : p_(begin), end_(end), line_(line), where_(where) {}

  /// The next token, or false at the end of the file.
  bool Next(std::string_view& token) {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\r' || *p_ == '\n')) {
      if (*p_ == '\n') ++line_;
      ++p_;
    }
    if (p_ == end_) return false;
    const char* start = p_;
    while (p_ < end_ && *p_ != ' ' && *p_ != '\t' && *p_ != '\r' && *p_ != '\n') ++p_;
    token = std::string_view(start, static_cast<std::size_t>(p_ - start));
    return true;
  }

  double Real(const PlyElement& e, std::uint64_t i, const PlyProperty& prop) {
    const std::string_view token = Token(e, i);
    std::string_view digits = token;
    if (!digits.empty() && digits[0] == '+') digits.remove_prefix(1);
    double value = 0.0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (ec == std::errc::result_out_of_range) {
      // Beyond double range: strtod gives ±HUGE_VAL (or 0 for underflow)
      // without throwing; ValidateMesh then reports the non-finite value.
      return std::strtod(std::string(digits).c_str(), nullptr);
    }
    if (ec != std::errc() || end != digits.data() + digits.size()) BadNumber(token, e, i, prop);
    return value;
  }

  std::int64_t Integer(const PlyElement& e, std::uint64_t i, const PlyProperty& prop) {
    const std::string_view token = Token(e, i);
    std::string_view digits = token;
    if (!digits.empty() && digits[0] == '+') digits.remove_prefix(1);
    std::int64_t value = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (ec == std::errc() && end == digits.data() + digits.size()) return value;
    // Some writers print integers as "3.0"; accept exact integral reals.
    double real = 0.0;
    const auto [rend, rec] = std::from_chars(digits.data(), digits.data() + digits.size(), real);
    if (rec == std::errc() && rend == digits.data() + digits.size() && std::isfinite(real) &&
        std::floor(real) == real && std::fabs(real) < 9.0e15) {
      return static_cast<std::int64_t>(real);
    }
    BadNumber(token, e, i, prop);
  }

  void Skip(const PlyElement& e, std::uint64_t i, const PlyProperty& prop) {
    if (!prop.is_list) {
      Token(e, i);
      return;
    }
    const std::int64_t count = Integer(e, i, prop);
    if (count < 0) Fail(where_, At() + "negative list length in " + Name(e, i));
    for (std::int64_t k = 0; k < count; ++k) Token(e, i);
  }

  std::string At() const { return "line " + std::to_string(line_) + ": "; }

 private:
  std::string_view Token(const PlyElement& e, std::uint64_t i) {
    std::string_view token;
    if (!Next(token)) PlyTruncated(where_, e, i);
    return token;
  }

  static std::string Name(const PlyElement& e, std::uint64_t i) {
    return e.name + " " + std::to_string(i);
  }

  [[noreturn]] void BadNumber(std::string_view token, const PlyElement& e, std::uint64_t i,
                              const PlyProperty& prop) const {
    Fail(where_, At() + "'" + std::string(token.substr(0, 40)) + "' is not a valid " +
                     (PlyTypeIsInteger(prop.is_list ? prop.count_type : prop.type) ? "integer"
                                                                                    : "number") +
                     " (property '" + prop.name + "' of " + Name(e, i) + ")");
  }

  const char* p_;
  const char* end_;
  int line_;
  const std::string& where_;
};

void ReadVertices(AsciiReader& reader, const PlyLayout& layout, std::size_t body_bytes,
                  Mesh& mesh) {
  const PlyElement& e = *layout.vertex;
  std::vector<int> field_of(e.properties.size(), -1);
  for (int f = 0; f < layout.num_fields; ++f) {
    field_of[layout.field[f]] = f;
    // A value takes at least two bytes (digit and separator).
    PlyFieldArray(mesh, f).reserve(std::min<std::uint64_t>(e.count, body_bytes / 6));
  }
  for (std::uint64_t i = 0; i < e.count; ++i) {
    for (std::size_t p = 0; p < e.properties.size(); ++p) {
      const PlyProperty& prop = e.properties[p];
      if (field_of[p] < 0) {
        reader.Skip(e, i, prop);
        continue;
      }
      PlyFieldArray(mesh, field_of[p]).push_back(static_cast<float>(reader.Real(e, i, prop)));
    }
  }
}

void ReadFaces(AsciiReader& reader, const PlyLayout& layout, FaceSink& sink) {
  const PlyElement& e = *layout.face;
  std::vector<std::int64_t> polygon;
  for (std::uint64_t i = 0; i < e.count; ++i) {
    for (int p = 0; p < static_cast<int>(e.properties.size()); ++p) {
      const PlyProperty& prop = e.properties[p];
      if (p != layout.index_list) {
        reader.Skip(e, i, prop);
        continue;
      }
      const std::int64_t count = reader.Integer(e, i, prop);
      sink.CheckCount(i, count);
      // Ascii indices take at least two bytes each, so `count` is bounded by
      // the tokens the reader can still deliver; grow as they arrive.
      polygon.clear();
      for (std::int64_t k = 0; k < count; ++k) {
        PlyProperty item = prop;
        item.is_list = false;
        polygon.push_back(reader.Integer(e, i, item));
      }
      sink.Polygon(i, polygon.data(), polygon.size());
    }
  }
}

}  // namespace

void ReadPlyAsciiBody(const MappedFile& file, const PlyHeader& header, const PlyLayout& layout,
                      Mesh& mesh, const std::string& where) {
  const char* begin = reinterpret_cast<const char*>(file.data()) + header.body_offset;
  const char* end = reinterpret_cast<const char*>(file.data()) + file.size();
  AsciiReader reader(begin, end, header.body_line, where);
  FaceSink sink(mesh, layout.vertex->count, where);
  const auto body_bytes = static_cast<std::size_t>(end - begin);
  for (const PlyElement& e : header.elements) {
    if (&e == layout.vertex) {
      ReadVertices(reader, layout, body_bytes, mesh);
    } else if (&e == layout.face) {
      ReadFaces(reader, layout, sink);
    } else {
      for (std::uint64_t i = 0; i < e.count; ++i) {
        for (const PlyProperty& prop : e.properties) reader.Skip(e, i, prop);
      }
    }
  }
  std::string_view extra;
  if (reader.Next(extra)) {
    Fail(where, reader.At() + "data after the last element: the header's element counts are " +
                    "smaller than the data");
  }
}

}  // namespace tessera::scene::detail
