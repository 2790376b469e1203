// PLY body readers (ascii, binary little/big endian) into a SoA Mesh. The
// file is memory-mapped; binary vertices of fixed size are decoded from
// precomputed offsets and "uchar count + 32-bit index" triangles take a tight
// loop, so tens of millions of triangles load at memory speed. Element and
// face numbers in messages are 0-based.
#include <algorithm>
#include <bit>
#include <charconv>
#include <cstring>
#include <limits>
#include <string_view>

#include "scene/detail/ply.h"

namespace tessera::scene::detail {
namespace {

// --- binary ------------------------------------------------------------------

template <bool kSwap, typename T>
T Load(const unsigned char* p) {
  T value;
  if constexpr (kSwap && sizeof(T) > 1) {
    unsigned char bytes[sizeof(T)];
    for (std::size_t i = 0; i < sizeof(T); ++i) bytes[i] = p[sizeof(T) - 1 - i];
    std::memcpy(&value, bytes, sizeof(T));
  } else {
    std::memcpy(&value, p, sizeof(T));
  }
  return value;
}

template <bool kSwap>
double LoadReal(const unsigned char* p, PlyType type) {
  switch (type) {
    case PlyType::kInt8: return Load<kSwap, std::int8_t>(p);
    case PlyType::kUint8: return Load<kSwap, std::uint8_t>(p);
    case PlyType::kInt16: return Load<kSwap, std::int16_t>(p);
    case PlyType::kUint16: return Load<kSwap, std::uint16_t>(p);
    case PlyType::kInt32: return Load<kSwap, std::int32_t>(p);
    case PlyType::kUint32: return Load<kSwap, std::uint32_t>(p);
    case PlyType::kFloat32: return Load<kSwap, float>(p);
    case PlyType::kFloat64: return Load<kSwap, double>(p);
  }
  return 0.0;
}

template <bool kSwap>
std::int64_t LoadInteger(const unsigned char* p, PlyType type) {
  switch (type) {
    case PlyType::kInt8: return Load<kSwap, std::int8_t>(p);
    case PlyType::kUint8: return Load<kSwap, std::uint8_t>(p);
    case PlyType::kInt16: return Load<kSwap, std::int16_t>(p);
    case PlyType::kUint16: return Load<kSwap, std::uint16_t>(p);
    case PlyType::kInt32: return Load<kSwap, std::int32_t>(p);
    case PlyType::kUint32: return Load<kSwap, std::uint32_t>(p);
    default: return 0;  // item types of index lists are checked to be integers
  }
}

template <bool kSwap>
class BinaryReader {
 public:
  BinaryReader(const unsigned char* begin, const unsigned char* end, const std::string& where)
      : p_(begin), end_(end), where_(where) {}

  std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }

  /// Advances over one value (or list) of `prop`; false if the file ends.
  bool SkipProperty(const PlyProperty& prop) {
    if (!prop.is_list) return Advance(PlyTypeSize(prop.type));
    const std::size_t count_size = PlyTypeSize(prop.count_type);
    if (remaining() < count_size) return false;
    const std::int64_t count = LoadInteger<kSwap>(p_, prop.count_type);
    p_ += count_size;
    if (count < 0) Fail(where_, "list '" + prop.name + "' has a negative length");
    if (remaining() / PlyTypeSize(prop.type) < static_cast<std::uint64_t>(count)) return false;
    p_ += static_cast<std::size_t>(count) * PlyTypeSize(prop.type);
    return true;
  }

  /// Advances over one record of `e`, returning false if the file ends first.
  bool SkipRecord(const PlyElement& e) {
    for (const PlyProperty& prop : e.properties) {
      if (!SkipProperty(prop)) return false;
    }
    return true;
  }

  void SkipElement(const PlyElement& e) {
    if (e.FixedSize()) {
      const std::size_t stride = e.MinRecordBytes();
      if (stride != 0 && remaining() / stride < e.count) {
        PlyTruncated(where_, e, remaining() / stride);
      }
      p_ += static_cast<std::size_t>(e.count) * stride;
      return;
    }
    for (std::uint64_t i = 0; i < e.count; ++i) {
      if (!SkipRecord(e)) PlyTruncated(where_, e, i);
    }
  }

  void ReadVertices(const PlyLayout& layout, Mesh& mesh) {
    const PlyElement& e = *layout.vertex;
    // Prove the body can hold every record before allocating for them.
    const std::size_t min_bytes = e.MinRecordBytes();
    if (remaining() / min_bytes < e.count) FindTruncation(e);
    const auto n = static_cast<std::size_t>(e.count);
    float* out[kNumPlyFields] = {};
    for (int f = 0; f < layout.num_fields; ++f) {
      PlyFieldArray(mesh, f).resize(n);
      out[f] = PlyFieldArray(mesh, f).data();
    }
    if (!e.FixedSize()) {
      ReadVariableVertices(layout, out);
      return;
    }
    const std::size_t stride = min_bytes;
    for (int f = 0; f < layout.num_fields; ++f) {
      std::size_t offset = 0;
      for (int p = 0; p < layout.field[f]; ++p) offset += PlyTypeSize(e.properties[p].type);
      const PlyType type = e.properties[layout.field[f]].type;
      // One pass per field: a strided gather with a loop-invariant type.
      const unsigned char* src = p_ + offset;
      float* dst = out[f];
      if (type == PlyType::kFloat32) {
        for (std::size_t i = 0; i < n; ++i) dst[i] = Load<kSwap, float>(src + i * stride);
      } else {
        for (std::size_t i = 0; i < n; ++i) {
          dst[i] = static_cast<float>(LoadReal<kSwap>(src + i * stride, type));
        }
      }
    }
    p_ += n * stride;
  }

  void ReadFaces(const PlyLayout& layout, FaceSink& sink) {
    const PlyElement& e = *layout.face;
    const PlyProperty& list = e.properties[layout.index_list];
    const std::size_t count_size = PlyTypeSize(list.count_type);
    const std::size_t index_size = PlyTypeSize(list.type);
    // Common layout: the list is the only property, a uchar count and 32-bit
    // indices; a triangle record is then exactly 13 bytes.
    const bool fast = e.properties.size() == 1 && count_size == 1 && index_size == 4;
    const std::uint64_t num_vertices = layout.vertex->count;
    std::vector<std::uint32_t>& indices = sink.indices();
    std::vector<std::int64_t> polygon;
    for (std::uint64_t i = 0; i < e.count; ++i) {
      if (fast && remaining() >= 13 && p_[0] == 3) {
        // Indices compared as unsigned: a negative int32 becomes >= 2^31 and
        // fails the range test too; the slow call then names it.
        const std::uint32_t a = Load<kSwap, std::uint32_t>(p_ + 1);
        const std::uint32_t b = Load<kSwap, std::uint32_t>(p_ + 5);
        const std::uint32_t c = Load<kSwap, std::uint32_t>(p_ + 9);
        if ((a >= num_vertices) | (b >= num_vertices) | (c >= num_vertices)) {
          sink.Triangle(i, LoadInteger<kSwap>(p_ + 1, list.type),
                        LoadInteger<kSwap>(p_ + 5, list.type),
                        LoadInteger<kSwap>(p_ + 9, list.type));
        }
        indices.push_back(a);
        indices.push_back(b);
        indices.push_back(c);
        p_ += 13;
        continue;
      }
      for (int p = 0; p < static_cast<int>(e.properties.size()); ++p) {
        const PlyProperty& prop = e.properties[p];
        if (p != layout.index_list) {
          if (!SkipProperty(prop)) PlyTruncated(where_, e, i);
          continue;
        }
        if (remaining() < count_size) PlyTruncated(where_, e, i);
        const std::int64_t count = LoadInteger<kSwap>(p_, list.count_type);
        p_ += count_size;
        sink.CheckCount(i, count);
        if (remaining() / index_size < static_cast<std::uint64_t>(count)) {
          PlyTruncated(where_, e, i);
        }
        polygon.resize(static_cast<std::size_t>(count));
        for (auto& v : polygon) {
          v = LoadInteger<kSwap>(p_, list.type);
          p_ += index_size;
        }
        sink.Polygon(i, polygon.data(), polygon.size());
      }
    }
  }

 private:
  // Walks records of `e` without storing them to report where the file ends.
  [[noreturn]] void FindTruncation(const PlyElement& e) {
    for (std::uint64_t i = 0; i < e.count; ++i) {
      if (!SkipRecord(e)) PlyTruncated(where_, e, i);
    }
    PlyTruncated(where_, e, e.count);
  }

  bool Advance(std::size_t bytes) {
    if (remaining() < bytes) return false;
    p_ += bytes;
    return true;
  }

  void ReadVariableVertices(const PlyLayout& layout, float* const* out) {
    const PlyElement& e = *layout.vertex;
    std::vector<int> field_of(e.properties.size(), -1);
    for (int f = 0; f < layout.num_fields; ++f) field_of[layout.field[f]] = f;
    for (std::uint64_t i = 0; i < e.count; ++i) {
      for (std::size_t p = 0; p < e.properties.size(); ++p) {
        const PlyProperty& prop = e.properties[p];
        if (field_of[p] < 0) {
          if (!SkipProperty(prop)) PlyTruncated(where_, e, i);
          continue;
        }
        if (remaining() < PlyTypeSize(prop.type)) PlyTruncated(where_, e, i);
        out[field_of[p]][i] = static_cast<float>(LoadReal<kSwap>(p_, prop.type));
        p_ += PlyTypeSize(prop.type);
      }
    }
  }

  const unsigned char* p_;
  const unsigned char* end_;
  const std::string& where_;
};

template <bool kSwap>
void ReadBinaryBody(const MappedFile& file, const PlyHeader& header, const PlyLayout& layout,
                    Mesh& mesh, const std::string& where) {
  BinaryReader<kSwap> reader(file.data() + header.body_offset, file.data() + file.size(), where);
  FaceSink sink(mesh, layout.vertex->count, where);
  for (const PlyElement& e : header.elements) {
    if (&e == layout.vertex) {
      reader.ReadVertices(layout, mesh);
    } else if (&e == layout.face) {
      reader.ReadFaces(layout, sink);
    } else {
      reader.SkipElement(e);
    }
  }
  if (reader.remaining() != 0) {
    Fail(where, std::to_string(reader.remaining()) +
                    " bytes follow the last element: the header's element counts do not match "
                    "the data");
  }
}

}  // namespace

Mesh LoadPly(const std::filesystem::path& path, const std::string& where) {
  const MappedFile file(path, where);
  const PlyHeader header = ParsePlyHeader(file.data(), file.size(), where);
  const PlyLayout layout = ResolvePlyLayout(header, where);
  const std::uint64_t num_vertices = layout.vertex->count;
  const std::uint64_t num_faces = layout.face->count;
  // Budget before allocating: 4 bytes per field per vertex and at least one
  // triangle (3 × u32) per face. Counts near 2^64 would overflow the product,
  // so they are rejected by the division form first.
  const std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max() / 32;
  const std::string declared = "the header's " + std::to_string(num_vertices) +
                               " vertices and " + std::to_string(num_faces) + " faces";
  if (num_vertices > kMax || num_faces > kMax) {
    CheckMemory(where, std::numeric_limits<std::uint64_t>::max(), declared);
  }
  CheckMemory(where, num_vertices * 4 * layout.num_fields + num_faces * 12, declared);
  if (num_vertices > std::numeric_limits<std::uint32_t>::max()) {
    Fail(where, declared + ": more than 2^32-1 vertices do not fit 32-bit indices");
  }
  // Reserve no more triangles than the body could hold (a lying header must
  // not make us allocate): each face takes at least its count and 3 indices.
  const PlyProperty& list = layout.face->properties[layout.index_list];
  const std::size_t min_face_bytes = header.format == PlyFormat::kAscii
                                         ? 8  // "3 0 1 2\n"
                                         : layout.face->MinRecordBytes() +
                                               3 * PlyTypeSize(list.type);
  const std::size_t body_bytes = file.size() - header.body_offset;
  Mesh mesh;
  mesh.indices.reserve(3 * std::min<std::uint64_t>(num_faces, body_bytes / min_face_bytes));
  if (header.format == PlyFormat::kAscii) {
    ReadPlyAsciiBody(file, header, layout, mesh, where);
  } else {
    // Byte swapping is needed exactly when the file's order is not the machine's.
    const bool file_little = header.format == PlyFormat::kBinaryLittleEndian;
    if (file_little == (std::endian::native == std::endian::little)) {
      ReadBinaryBody<false>(file, header, layout, mesh, where);
    } else {
      ReadBinaryBody<true>(file, header, layout, mesh, where);
    }
  }
  return mesh;
}

}  // namespace tessera::scene::detail
