// PLY body readers (ascii, binary little/big endian) into a SoA Mesh. The
// file is memory-mapped; binary vertices of fixed size are decoded from
// precomputed offsets and "uchar count + 32-bit index" triangles take a tight
// loop. Both run in windows of ~16 MB, each parsed in parallel (TBB) and then
// released from memory, so 134M triangles load at memory speed without the
// file resident beside the mesh. Element and face numbers are 0-based.
#include <algorithm>
#include <bit>
#include <charconv>
#include <cstring>
#include <limits>
#include <string_view>
#include <type_traits>

#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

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

// Calls convert(value) on the value of `type` at p, loaded as its own C++
// type: the one switch over PlyType that LoadReal and LoadInteger share.
template <bool kSwap, typename Convert>
auto LoadAs(const unsigned char* p, PlyType type, Convert convert) {
  switch (type) {
    case PlyType::kInt8: return convert(Load<kSwap, std::int8_t>(p));
    case PlyType::kUint8: return convert(Load<kSwap, std::uint8_t>(p));
    case PlyType::kInt16: return convert(Load<kSwap, std::int16_t>(p));
    case PlyType::kUint16: return convert(Load<kSwap, std::uint16_t>(p));
    case PlyType::kInt32: return convert(Load<kSwap, std::int32_t>(p));
    case PlyType::kUint32: return convert(Load<kSwap, std::uint32_t>(p));
    case PlyType::kFloat32: return convert(Load<kSwap, float>(p));
    case PlyType::kFloat64: return convert(Load<kSwap, double>(p));
  }
  return convert(std::int8_t{0});
}

template <bool kSwap>
double LoadReal(const unsigned char* p, PlyType type) {
  return LoadAs<kSwap>(p, type, [](auto v) { return static_cast<double>(v); });
}

template <bool kSwap>
std::int64_t LoadInteger(const unsigned char* p, PlyType type) {
  return LoadAs<kSwap>(p, type, [](auto v) -> std::int64_t {
    // Item and count types of index lists are checked to be integers, so a
    // real type here is never reached; it reads as 0 as before.
    if constexpr (std::is_integral_v<decltype(v)>) {
      return v;
    } else {
      return 0;
    }
  });
}

template <bool kSwap>
class BinaryReader {
 public:
  BinaryReader(const MappedFile& file, std::size_t offset, Progress& progress,
               const std::string& where)
      : file_(file), body_(file.data() + offset), p_(body_), end_(file.data() + file.size()),
        progress_(progress), where_(where) {}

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
    std::size_t offset[kNumPlyFields] = {};
    PlyType type[kNumPlyFields] = {};
    for (int f = 0; f < layout.num_fields; ++f) {
      for (int p = 0; p < layout.field[f]; ++p) offset[f] += PlyTypeSize(e.properties[p].type);
      type[f] = e.properties[layout.field[f]].type;
    }
    const std::size_t stride = min_bytes;
    const std::size_t window = std::max<std::size_t>(1, kWindowBytes / stride);
    for (std::size_t first = 0; first < n; first += window) {
      const std::size_t count = std::min(window, n - first);
      const unsigned char* begin = p_;
      file_.Prefetch(begin, begin + count * stride);
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count),
                        [&](const tbb::blocked_range<std::size_t>& r) {
                          for (int f = 0; f < layout.num_fields; ++f) {
                            GatherField(begin + offset[f], stride, type[f], r, out[f] + first);
                          }
                        });
      p_ += count * stride;
      Consumed(begin);
    }
  }

  void ReadFaces(const PlyLayout& layout, FaceSink& sink) {
    const PlyElement& e = *layout.face;
    const PlyProperty& list = e.properties[layout.index_list];
    // Common layout: the list is the only property, a uchar count and 32-bit
    // indices; a triangle record is then exactly 13 bytes.
    const bool fast = e.properties.size() == 1 && PlyTypeSize(list.count_type) == 1 &&
                      PlyTypeSize(list.type) == 4;
    std::vector<std::int64_t> polygon;
    // The fast window adapts to where polygons are: it doubles after a full
    // window and shrinks to twice the run it took after a short one, so the
    // work a short window decodes in vain stays within 2x of what it keeps.
    std::size_t window_cap = kWindowBytes / 13;
    std::uint64_t i = 0;
    while (i < e.count) {
      if (fast) {
        const auto window = static_cast<std::size_t>(std::min<std::uint64_t>(
            {window_cap, e.count - i, remaining() / 13}));
        const std::size_t taken = ReadTriangleWindow(layout.vertex->count, window,
                                                     sink.indices());
        i += taken;
        if (window > 0 && taken == window) {
          window_cap = std::min(kWindowBytes / 13, 2 * window_cap);
          continue;
        }
        window_cap = std::max(kMinFastWindow, 2 * taken);
      }
      // A run of records for the general code: after a record the fast loop
      // cannot take (a polygon, a bad index, the end of the file), or of a
      // general layout. Runs amortize the parallel call over polygon runs.
      const unsigned char* begin = p_;
      const std::uint64_t slow_end =
          std::min(e.count, i + (fast ? kSlowRunRecords : kSlowWindowRecords));
      for (; i < slow_end; ++i) ReadFaceRecord(e, layout.index_list, i, sink, polygon);
      Consumed(begin);
    }
  }

 private:
  // 16 MiB of file per window: large enough that a parallel pass over it
  // amortizes its tasks (1.29M triangles), small enough to bound the
  // resident part of the mapping.
  static constexpr std::size_t kWindowBytes = std::size_t{16} << 20;
  static constexpr std::uint64_t kSlowWindowRecords = std::uint64_t{1} << 20;
  static constexpr std::uint64_t kSlowRunRecords = 1024;
  static constexpr std::size_t kMinFastWindow = 4096;

  // Drops the parsed bytes [begin, p_) from memory and reports progress.
  void Consumed(const unsigned char* begin) {
    file_.Release(begin, p_);
    progress_.Update(static_cast<std::uint64_t>(p_ - body_));
  }

  static void GatherField(const unsigned char* src, std::size_t stride, PlyType type,
                          const tbb::blocked_range<std::size_t>& r, float* dst) {
    // A strided gather with a loop-invariant type.
    if (type == PlyType::kFloat32) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        dst[i] = Load<kSwap, float>(src + i * stride);
      }
      return;
    }
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      dst[i] = static_cast<float>(LoadReal<kSwap>(src + i * stride, type));
    }
  }

  // Decodes up to `window` 13-byte triangle records in parallel and appends
  // them to `indices`; stops before the first record that is not a triangle
  // with indices below num_vertices (the caller reads that one slowly, and
  // names it if it is bad). Returns how many records were taken.
  std::size_t ReadTriangleWindow(std::uint64_t num_vertices, std::size_t window,
                                 std::vector<std::uint32_t>& indices) {
    if (window == 0) return 0;
    const unsigned char* begin = p_;
    file_.Prefetch(begin, begin + 13 * window);
    const std::size_t base = indices.size();
    indices.resize(base + 3 * window);  // within the reservation of LoadPly
    std::uint32_t* out = indices.data() + base;
    // Each range decodes up to its first bad record; the smallest of those
    // is the first bad record of the window, and all before it are written.
    const std::size_t good = tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, window), window,
        [&](const tbb::blocked_range<std::size_t>& r, std::size_t first_bad) {
          for (std::size_t k = r.begin(); k != r.end(); ++k) {
            const unsigned char* q = begin + 13 * k;
            // Compared as unsigned: a negative int32 becomes >= 2^31 and
            // fails the range test too.
            const std::uint32_t a = Load<kSwap, std::uint32_t>(q + 1);
            const std::uint32_t b = Load<kSwap, std::uint32_t>(q + 5);
            const std::uint32_t c = Load<kSwap, std::uint32_t>(q + 9);
            if ((q[0] != 3) | (a >= num_vertices) | (b >= num_vertices) | (c >= num_vertices)) {
              return std::min(first_bad, k);
            }
            out[3 * k] = a, out[3 * k + 1] = b, out[3 * k + 2] = c;
          }
          return first_bad;
        },
        [](std::size_t x, std::size_t y) { return std::min(x, y); });
    indices.resize(base + 3 * good);
    p_ += 13 * good;
    Consumed(begin);
    return good;
  }

  void ReadFaceRecord(const PlyElement& e, int index_list, std::uint64_t i, FaceSink& sink,
                      std::vector<std::int64_t>& polygon) {
    const PlyProperty& list = e.properties[index_list];
    const std::size_t count_size = PlyTypeSize(list.count_type);
    const std::size_t index_size = PlyTypeSize(list.type);
    for (int p = 0; p < static_cast<int>(e.properties.size()); ++p) {
      const PlyProperty& prop = e.properties[p];
      if (p != index_list) {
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

  const MappedFile& file_;
  const unsigned char* body_;
  const unsigned char* p_;
  const unsigned char* end_;
  Progress& progress_;
  const std::string& where_;
};

template <bool kSwap>
void ReadBinaryBody(const MappedFile& file, const PlyHeader& header, const PlyLayout& layout,
                    Mesh& mesh, const std::string& where) {
  Progress progress("loading " + std::filesystem::path(where).filename().string(),
                    file.size() - header.body_offset);
  BinaryReader<kSwap> reader(file, header.body_offset, progress, where);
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
