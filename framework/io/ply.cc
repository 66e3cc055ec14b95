#include "framework/io/ply.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <climits>
#include <cmath>
#include <limits>
#include <type_traits>
#include <cstring>
#include <fstream>
#include <sstream>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/io/input_file.h"
#include "framework/io/limits.h"

namespace ccgs::io {
namespace fs = std::filesystem;

static_assert(std::endian::native == std::endian::little, "the PLY code assumes a little-endian host");

const char* PlyTypeName(PlyType type) {
  static const char* kNames[] = {"char", "uchar", "short", "ushort", "int", "uint", "float", "double"};
  return kNames[static_cast<int>(type)];
}

std::size_t PlyTypeSize(PlyType type) {
  static const std::size_t kSizes[] = {1, 1, 2, 2, 4, 4, 4, 8};
  return kSizes[static_cast<int>(type)];
}

std::size_t PlyProperty::value_count() const {
  return std::visit([](const auto& v) { return v.size(); }, values);
}

namespace {

bool ParseTypeName(const std::string& s, PlyType* type) {
  static const std::pair<const char*, PlyType> kNames[] = {
      {"char", PlyType::kInt8},     {"int8", PlyType::kInt8},       {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},   {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16}, {"uint16", PlyType::kUint16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},   {"uint", PlyType::kUint32},     {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32}, {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  for (const auto& [name, t] : kNames) {
    if (s == name) {
      *type = t;
      return true;
    }
  }
  return false;
}

PlyValues MakeValues(PlyType type) {
  switch (type) {
    case PlyType::kInt8: return std::vector<std::int8_t>();
    case PlyType::kUint8: return std::vector<std::uint8_t>();
    case PlyType::kInt16: return std::vector<std::int16_t>();
    case PlyType::kUint16: return std::vector<std::uint16_t>();
    case PlyType::kInt32: return std::vector<std::int32_t>();
    case PlyType::kUint32: return std::vector<std::uint32_t>();
    case PlyType::kFloat32: return std::vector<float>();
    case PlyType::kFloat64: return std::vector<double>();
  }
  return std::vector<float>();
}

std::string Where(const PlyElement& e) {
  return (e.source().empty() ? std::string() : e.source() + ": ") + "element '" + e.name() + "'";
}

// Converts a column to Out. Into an integer type every value must be finite, integral and in
// range (a float label of 2.7, NaN or 1e20 is an error naming the row, never a silent cast).
template <typename Out>
std::vector<Out> ConvertProperty(const PlyElement& e, std::string_view name) {
  const PlyProperty& p = e.Property(name);
  return std::visit(
      [&](const auto& v) {
        using In = typename std::decay_t<decltype(v)>::value_type;
        std::vector<Out> out(v.size());
        for (std::size_t i = 0; i < v.size(); ++i) {
          if constexpr (std::is_integral_v<Out>) {
            const double x = static_cast<double>(v[i]);
            if constexpr (!std::is_integral_v<In> || sizeof(In) >= sizeof(Out)) {
              CCGS_CHECK_INPUT(std::isfinite(x) && x == std::floor(x) &&
                                   x >= static_cast<double>(std::numeric_limits<Out>::min()) &&
                                   x <= static_cast<double>(std::numeric_limits<Out>::max()),
                               Where(e) << ": property '" << name << "' row " << i << ": " << x
                                        << " is not an integer that fits " << PlyTypeName(PlyTypeOf<Out>()));
            }
          }
          out[i] = static_cast<Out>(v[i]);
        }
        return out;
      },
      p.values);
}

template <typename T>
T ByteSwap(T v) {
  if constexpr (sizeof(T) == 1) {
    return v;
  } else {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    std::reverse(b, b + sizeof(T));
    std::memcpy(&v, b, sizeof(T));
    return v;
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// PlyElement

PlyElement& PlyElement::AddProperty(PlyProperty property) {
  CCGS_CHECK(!Has(property.name), Where(*this) << ": property '" << property.name << "' already exists");
  if (property.is_list) {
    CCGS_CHECK(property.offsets.size() == rows_ + 1 && property.offsets.front() == 0 &&
                   property.offsets.back() == property.value_count(),
               Where(*this) << ": list property '" << property.name << "' needs " << rows_ + 1
                            << " offsets ending at its value count");
    CCGS_CHECK(property.count_type != PlyType::kFloat32 && property.count_type != PlyType::kFloat64,
               Where(*this) << ": list count type of '" << property.name << "' must be an integer type");
  } else {
    CCGS_CHECK(property.value_count() == rows_, Where(*this) << ": property '" << property.name << "' has "
                                                             << property.value_count() << " values for " << rows_
                                                             << " rows");
  }
  properties_.push_back(std::move(property));
  return *this;
}

template <typename T>
PlyElement& PlyElement::Add(std::string name, std::vector<T> values) {
  PlyProperty p;
  p.name = std::move(name);
  p.values = std::move(values);
  return AddProperty(std::move(p));
}

template <typename T>
PlyElement& PlyElement::AddList(std::string name, std::vector<T> values, std::size_t items_per_row,
                                PlyType count_type) {
  CCGS_CHECK(values.size() == rows_ * items_per_row, Where(*this) << ": list property '" << name << "' has "
                                                                  << values.size() << " values, expected "
                                                                  << rows_ * items_per_row);
  std::vector<std::uint32_t> offsets(rows_ + 1);
  for (std::size_t r = 0; r <= rows_; ++r) offsets[r] = static_cast<std::uint32_t>(r * items_per_row);
  return AddList(std::move(name), std::move(values), std::move(offsets), count_type);
}

template <typename T>
PlyElement& PlyElement::AddList(std::string name, std::vector<T> values, std::vector<std::uint32_t> offsets,
                                PlyType count_type) {
  PlyProperty p;
  p.name = std::move(name);
  p.values = std::move(values);
  p.is_list = true;
  p.count_type = count_type;
  p.offsets = std::move(offsets);
  return AddProperty(std::move(p));
}

bool PlyElement::Has(std::string_view name) const {
  return std::any_of(properties_.begin(), properties_.end(), [&](const PlyProperty& p) { return p.name == name; });
}

const PlyProperty& PlyElement::Property(std::string_view name) const {
  for (const PlyProperty& p : properties_) {
    if (p.name == name) return p;
  }
  CCGS_CHECK_INPUT(false, Where(*this) << " has no property '" << name << "'");
  return properties_.front();  // unreachable
}

template <typename T>
const std::vector<T>& PlyElement::Get(std::string_view name) const {
  const PlyProperty& p = Property(name);
  CCGS_CHECK_INPUT(p.type() == PlyTypeOf<T>(), Where(*this) << ": property '" << name << "' is "
                                                            << PlyTypeName(p.type()) << ", not "
                                                            << PlyTypeName(PlyTypeOf<T>()));
  return std::get<std::vector<T>>(p.values);
}

std::vector<float> PlyElement::GetFloat(std::string_view name) const { return ConvertProperty<float>(*this, name); }
std::vector<double> PlyElement::GetDouble(std::string_view name) const {
  return ConvertProperty<double>(*this, name);
}
std::vector<std::int32_t> PlyElement::GetInt(std::string_view name) const {
  return ConvertProperty<std::int32_t>(*this, name);
}

#define CCGS_PLY_INSTANTIATE(T)                                                                          \
  template PlyElement& PlyElement::Add<T>(std::string, std::vector<T>);                                 \
  template PlyElement& PlyElement::AddList<T>(std::string, std::vector<T>, std::size_t, PlyType);       \
  template PlyElement& PlyElement::AddList<T>(std::string, std::vector<T>, std::vector<std::uint32_t>, \
                                              PlyType);                                                 \
  template const std::vector<T>& PlyElement::Get<T>(std::string_view) const;
CCGS_PLY_INSTANTIATE(std::int8_t)
CCGS_PLY_INSTANTIATE(std::uint8_t)
CCGS_PLY_INSTANTIATE(std::int16_t)
CCGS_PLY_INSTANTIATE(std::uint16_t)
CCGS_PLY_INSTANTIATE(std::int32_t)
CCGS_PLY_INSTANTIATE(std::uint32_t)
CCGS_PLY_INSTANTIATE(float)
CCGS_PLY_INSTANTIATE(double)
#undef CCGS_PLY_INSTANTIATE

bool PlyData::Has(std::string_view element) const {
  return std::any_of(elements.begin(), elements.end(), [&](const PlyElement& e) { return e.name() == element; });
}

const PlyElement& PlyData::Element(std::string_view element) const {
  for (const PlyElement& e : elements) {
    if (e.name() == element) return e;
  }
  const std::string source = elements.empty() ? std::string() : elements.front().source();
  CCGS_CHECK_INPUT(false, (source.empty() ? "" : source + ": ") << "PLY has no element '" << element << "'");
  return elements.front();
}

PlyElement& PlyData::Element(std::string_view element) {
  return const_cast<PlyElement&>(static_cast<const PlyData*>(this)->Element(element));
}

// ---------------------------------------------------------------------------------------------
// Reading

namespace {

struct Header {
  PlyData data;
  std::size_t data_offset = 0;
};

Header ParseHeader(const fs::path& path, std::istream& in) {
  const std::string file = path.string();
  std::string line;
  std::getline(in, line);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  CCGS_CHECK_INPUT(line == "ply", file << ": not a PLY file (first line is not 'ply')");
  Header h;
  bool have_format = false;
  std::size_t line_number = 1;
  while (true) {
    CCGS_CHECK_INPUT(std::getline(in, line), file << ": truncated PLY header (no end_header)");
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (keyword.empty()) continue;
    if (keyword == "end_header") break;
    if (keyword == "comment" || keyword == "obj_info") {
      h.data.comments.push_back(line.size() > keyword.size() + 1 ? line.substr(keyword.size() + 1) : "");
    } else if (keyword == "format") {
      std::string format, version;
      words >> format >> version;
      if (format == "binary_little_endian") {
        h.data.format = PlyFormat::kBinaryLittleEndian;
      } else if (format == "binary_big_endian") {
        h.data.format = PlyFormat::kBinaryBigEndian;
      } else if (format == "ascii") {
        h.data.format = PlyFormat::kAscii;
      } else {
        CCGS_CHECK_INPUT(false, file << ": line " << line_number << ": unknown PLY format '" << format << "'");
      }
      have_format = true;
    } else if (keyword == "element") {
      std::string name;
      long long count = -1;
      words >> name >> count;
      std::string rest;
      CCGS_CHECK_INPUT(!name.empty() && count >= 0 && !(words >> rest),
                       file << ": line " << line_number << ": bad element line '" << line << "'");
      CheckLimit(path, "the row count of element '" + name + "'", static_cast<std::uint64_t>(count),
                 Limits().max_table_rows, "CCGS_MAX_TABLE_ROWS");
      h.data.elements.emplace_back(name, static_cast<std::size_t>(count));
      h.data.elements.back().set_source(file);
    } else if (keyword == "property") {
      CCGS_CHECK_INPUT(!h.data.elements.empty(), file << ": line " << line_number << ": property before element");
      std::string type_name;
      words >> type_name;
      PlyProperty p;
      if (type_name == "list") {
        std::string count_name, value_name;
        words >> count_name >> value_name >> p.name;
        PlyType count_type{}, value_type{};
        CCGS_CHECK_INPUT(ParseTypeName(count_name, &count_type) && ParseTypeName(value_name, &value_type),
                         file << ": line " << line_number << ": unknown type in '" << line << "'");
        CCGS_CHECK_INPUT(count_type != PlyType::kFloat32 && count_type != PlyType::kFloat64,
                         file << ": line " << line_number << ": list count type must be an integer");
        p.is_list = true;
        p.count_type = count_type;
        p.values = MakeValues(value_type);
      } else {
        words >> p.name;
        PlyType type{};
        CCGS_CHECK_INPUT(ParseTypeName(type_name, &type),
                         file << ": line " << line_number << ": unknown property type '" << type_name << "'");
        p.values = MakeValues(type);
      }
      CCGS_CHECK_INPUT(!p.name.empty(), file << ": line " << line_number << ": property without a name");
      for (const PlyProperty& earlier : h.data.elements.back().properties()) {
        CCGS_CHECK_INPUT(earlier.name != p.name, file << ": line " << line_number << ": property '" << p.name
                                                      << "' appears twice in element '"
                                                      << h.data.elements.back().name() << "'");
      }
      h.data.elements.back().properties().push_back(std::move(p));
    } else {
      CCGS_CHECK_INPUT(false, file << ": line " << line_number << ": unknown header keyword '" << keyword << "'");
    }
  }
  CCGS_CHECK_INPUT(have_format, file << ": PLY header has no format line");
  h.data_offset = static_cast<std::size_t>(in.tellg());
  return h;
}

// Reads the fixed-size binary rows of an element with scalar properties only, streaming row blocks
// small enough to stay in cache while every column takes its values from them.
void ReadFixedRows(const std::string& file, PlyElement& e, std::istream& in, bool swap) {
  std::size_t stride = 0;
  for (const PlyProperty& p : e.properties()) stride += PlyTypeSize(p.type());
  for (PlyProperty& p : e.properties()) std::visit([&](auto& values) { values.resize(e.rows()); }, p.values);
  constexpr std::size_t kBlockRows = 2048;
  std::vector<std::uint8_t> block(kBlockRows * stride);
  for (std::size_t begin = 0; begin < e.rows(); begin += kBlockRows) {
    const std::size_t end = std::min(e.rows(), begin + kBlockRows);
    const std::size_t bytes = (end - begin) * stride;
    in.read(reinterpret_cast<char*>(block.data()), static_cast<std::streamsize>(bytes));
    CCGS_CHECK_INPUT(static_cast<std::size_t>(in.gcount()) == bytes,
                     file << ": truncated PLY data: element '" << e.name() << "' needs " << e.rows() * stride
                          << " bytes, file ends after row " << begin + in.gcount() / std::max<std::size_t>(stride, 1)
                          << " of " << e.rows());
    std::size_t offset = 0;
    for (PlyProperty& p : e.properties()) {
      std::visit(
          [&](auto& values) {
            using T = typename std::decay_t<decltype(values)>::value_type;
            const std::uint8_t* src = block.data() + offset;
            for (std::size_t r = begin; r < end; ++r) std::memcpy(&values[r], src + (r - begin) * stride, sizeof(T));
            if (swap) {
              for (std::size_t r = begin; r < end; ++r) values[r] = ByteSwap(values[r]);
            }
          },
          p.values);
      offset += PlyTypeSize(p.type());
    }
  }
}

class BinaryCursor {
 public:
  BinaryCursor(const std::string& file, const std::uint8_t* data, std::size_t size, std::size_t* pos, bool swap)
      : file_(file), data_(data), size_(size), pos_(pos), swap_(swap) {}
  template <typename T>
  T Read(const PlyElement& e) {
    CCGS_CHECK_INPUT(*pos_ + sizeof(T) <= size_, file_ << ": truncated PLY data in element '" << e.name() << "'");
    T v;
    std::memcpy(&v, data_ + *pos_, sizeof(T));
    *pos_ += sizeof(T);
    return swap_ ? ByteSwap(v) : v;
  }
  double ReadAs(PlyType type, const PlyElement& e) {
    switch (type) {
      case PlyType::kInt8: return Read<std::int8_t>(e);
      case PlyType::kUint8: return Read<std::uint8_t>(e);
      case PlyType::kInt16: return Read<std::int16_t>(e);
      case PlyType::kUint16: return Read<std::uint16_t>(e);
      case PlyType::kInt32: return Read<std::int32_t>(e);
      case PlyType::kUint32: return Read<std::uint32_t>(e);
      case PlyType::kFloat32: return Read<float>(e);
      case PlyType::kFloat64: return Read<double>(e);
    }
    return 0;
  }

 private:
  const std::string& file_;
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t* pos_;
  bool swap_;
};

class AsciiCursor {
 public:
  AsciiCursor(const std::string& file, const char* data, std::size_t size) : file_(file), p_(data), end_(data + size) {}
  // Only whitespace left.
  bool AtEnd() {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\n' || *p_ == '\r' || *p_ == '\t')) ++p_;
    return p_ == end_;
  }
  double Next(const PlyElement& e) {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\n' || *p_ == '\r' || *p_ == '\t')) ++p_;
    CCGS_CHECK_INPUT(p_ < end_, file_ << ": truncated PLY data: element '" << e.name() << "' has too few values");
    double v = 0;
    const auto [next, ec] = std::from_chars(p_, end_, v);
    CCGS_CHECK_INPUT(ec == std::errc(), file_ << ": malformed value '"
                                              << std::string(p_, std::min<std::size_t>(16, end_ - p_))
                                              << "' in element '" << e.name() << "'");
    p_ = next;
    return v;
  }

 private:
  const std::string& file_;
  const char* p_;
  const char* end_;
};

// An ASCII value in the property's type: integers must be integral and in range (a cast of 1e20
// to int is undefined), floats must fit the float's range unless infinite in the file.
template <typename T>
T Checked(double v, const PlyElement& e, const PlyProperty& p, std::size_t row) {
  if constexpr (std::is_integral_v<T>) {
    CCGS_CHECK_INPUT(std::isfinite(v) && v == std::floor(v) && v >= static_cast<double>(std::numeric_limits<T>::min()) &&
                         v <= static_cast<double>(std::numeric_limits<T>::max()),
                     e.source() << ": row " << row << " of element '" << e.name() << "': " << v
                                << " is not a valid " << PlyTypeName(PlyTypeOf<T>()) << " for property '" << p.name
                                << "'");
  }
  return static_cast<T>(v);
}

template <typename Cursor, typename ReadOne>
void ReadRowsGeneric(PlyElement& e, Cursor& cursor, ReadOne read_one) {
  for (PlyProperty& p : e.properties()) {
    if (p.is_list) p.offsets.assign(1, 0);
    std::visit([&](auto& v) { v.reserve(e.rows()); }, p.values);
  }
  for (std::size_t r = 0; r < e.rows(); ++r) {
    for (PlyProperty& p : e.properties()) {
      std::visit(
          [&](auto& values) {
            using T = typename std::decay_t<decltype(values)>::value_type;
            if (p.is_list) {
              const double count = read_one(cursor, p.count_type);
              CCGS_CHECK_INPUT(count >= 0 && count < 1e8 && count == std::floor(count),
                               e.source() << ": bad list length " << count << " in row " << r << " of element '"
                                          << e.name() << "'");
              CCGS_CHECK_INPUT(values.size() + static_cast<std::size_t>(count) <= UINT32_MAX,
                               e.source() << ": list '" << p.name << "' of element '" << e.name()
                                          << "' holds more than 2^32 values");
              for (int i = 0; i < static_cast<int>(count); ++i) {
                values.push_back(Checked<T>(read_one(cursor, p.type()), e, p, r));
              }
              p.offsets.push_back(static_cast<std::uint32_t>(values.size()));
            } else {
              values.push_back(Checked<T>(read_one(cursor, p.type()), e, p, r));
            }
          },
          p.values);
    }
  }
}

// The fewest bytes the declared elements can take (lists empty, ASCII values one character and a
// separator), checked against what the file has before any column is allocated: a 97 kB file
// claiming 10M vertices is refused at once.
void CheckDeclaredSizes(const fs::path& path, const PlyData& ply, std::uint64_t available) {
  std::uint64_t needed = 0;
  for (const PlyElement& e : ply.elements) {
    std::uint64_t row_bytes = 0;
    for (const PlyProperty& p : e.properties()) {
      row_bytes += ply.format == PlyFormat::kAscii ? 2 : PlyTypeSize(p.is_list ? p.count_type : p.type());
    }
    std::uint64_t element_bytes = 0;
    const bool overflow = __builtin_mul_overflow(static_cast<std::uint64_t>(e.rows()), row_bytes, &element_bytes) ||
                          __builtin_add_overflow(needed, element_bytes, &needed);
    CCGS_CHECK_INPUT(!overflow && needed <= available + (ply.format == PlyFormat::kAscii ? 1 : 0),
                     path.string() << ": truncated PLY data: element '" << e.name() << "' declares " << e.rows()
                                   << " rows (at least " << row_bytes << " bytes each), but only " << available
                                   << " bytes follow the header");
  }
}

PlyData ReadPlyImpl(const fs::path& path, bool header_only) {
  const std::string file = path.string();
  const std::uint64_t file_size = RegularFileSize(path);
  std::ifstream in(path, std::ios::binary);
  CCGS_CHECK_INPUT(in, file << ": cannot open for reading");
  Header h = ParseHeader(path, in);
  if (header_only) return std::move(h.data);
  CheckDeclaredSizes(path, h.data, file_size - h.data_offset);
  // Elements with list properties (and ASCII files) are parsed from memory; fixed-size binary
  // elements stream straight from the file into their columns.
  std::vector<std::uint8_t> body;
  std::size_t pos = 0;
  bool in_memory = false;
  auto load_rest = [&] {
    if (in_memory) return;
    const std::streamoff here = in.tellg();
    body.resize(static_cast<std::size_t>(file_size) - static_cast<std::size_t>(here));
    in.read(reinterpret_cast<char*>(body.data()), static_cast<std::streamsize>(body.size()));
    CCGS_CHECK_INPUT(static_cast<std::size_t>(in.gcount()) == body.size(), file << ": read failed");
    in_memory = true;
  };
  in.seekg(static_cast<std::streamoff>(h.data_offset));
  if (h.data.format == PlyFormat::kAscii) {
    load_rest();
    AsciiCursor cursor(file, reinterpret_cast<const char*>(body.data()), body.size());
    for (PlyElement& e : h.data.elements) {
      ReadRowsGeneric(e, cursor, [&](AsciiCursor& c, PlyType) { return c.Next(e); });
    }
    CCGS_CHECK_INPUT(cursor.AtEnd(), file << ": unexpected data after the last element's rows");
  } else {
    const bool swap = h.data.format == PlyFormat::kBinaryBigEndian;
    for (PlyElement& e : h.data.elements) {
      const bool fixed = std::none_of(e.properties().begin(), e.properties().end(),
                                      [](const PlyProperty& p) { return p.is_list; });
      if (fixed && !in_memory) {
        ReadFixedRows(file, e, in, swap);
      } else {
        load_rest();
        BinaryCursor cursor(file, body.data(), body.size(), &pos, swap);
        ReadRowsGeneric(e, cursor, [&](BinaryCursor& c, PlyType t) { return c.ReadAs(t, e); });
      }
    }
    const std::uint64_t used = in_memory ? h.data_offset + (file_size - h.data_offset - body.size()) + pos
                                         : static_cast<std::uint64_t>(in.tellg());
    CCGS_CHECK_INPUT(used == file_size, file << ": " << file_size - used
                                             << " bytes of unexpected data after the last element's rows");
  }
  return std::move(h.data);
}

// ---------------------------------------------------------------------------------------------
// Writing

void WriteHeader(std::ostream& out, const PlyData& ply, PlyFormat format) {
  out << "ply\nformat "
      << (format == PlyFormat::kAscii              ? "ascii"
          : format == PlyFormat::kBinaryBigEndian ? "binary_big_endian"
                                                   : "binary_little_endian")
      << " 1.0\n";
  for (const std::string& c : ply.comments) out << "comment " << c << "\n";
  for (const PlyElement& e : ply.elements) {
    out << "element " << e.name() << " " << e.rows() << "\n";
    for (const PlyProperty& p : e.properties()) {
      if (p.is_list) {
        out << "property list " << PlyTypeName(p.count_type) << " " << PlyTypeName(p.type()) << " " << p.name << "\n";
      } else {
        out << "property " << PlyTypeName(p.type()) << " " << p.name << "\n";
      }
    }
  }
  out << "end_header\n";
}

template <typename T>
void PutBinary(std::vector<char>& buffer, T v, bool swap) {
  if (swap) v = ByteSwap(v);
  const std::size_t at = buffer.size();
  buffer.resize(at + sizeof(T));
  std::memcpy(buffer.data() + at, &v, sizeof(T));
}

void PutBinaryAs(std::vector<char>& buffer, PlyType type, double v, bool swap) {
  switch (type) {
    case PlyType::kInt8: PutBinary(buffer, static_cast<std::int8_t>(v), swap); break;
    case PlyType::kUint8: PutBinary(buffer, static_cast<std::uint8_t>(v), swap); break;
    case PlyType::kInt16: PutBinary(buffer, static_cast<std::int16_t>(v), swap); break;
    case PlyType::kUint16: PutBinary(buffer, static_cast<std::uint16_t>(v), swap); break;
    case PlyType::kInt32: PutBinary(buffer, static_cast<std::int32_t>(v), swap); break;
    case PlyType::kUint32: PutBinary(buffer, static_cast<std::uint32_t>(v), swap); break;
    case PlyType::kFloat32: PutBinary(buffer, static_cast<float>(v), swap); break;
    case PlyType::kFloat64: PutBinary(buffer, v, swap); break;
  }
}

template <typename T>
void PutAscii(std::vector<char>& buffer, T v) {
  char tmp[64];
  const auto result = std::to_chars(tmp, tmp + sizeof(tmp), v);
  buffer.insert(buffer.end(), tmp, result.ptr);
}

void WriteElementBinary(std::ostream& out, const PlyElement& e, bool swap) {
  const bool fixed = std::none_of(e.properties().begin(), e.properties().end(),
                                  [](const PlyProperty& p) { return p.is_list; });
  constexpr std::size_t kChunkRows = 2048;
  std::vector<char> buffer;
  if (fixed) {
    std::size_t stride = 0;
    for (const PlyProperty& p : e.properties()) stride += PlyTypeSize(p.type());
    for (std::size_t begin = 0; begin < e.rows(); begin += kChunkRows) {
      const std::size_t n = std::min(kChunkRows, e.rows() - begin);
      buffer.resize(n * stride);
      std::size_t offset = 0;
      for (const PlyProperty& p : e.properties()) {
        std::visit(
            [&](const auto& values) {
              using T = typename std::decay_t<decltype(values)>::value_type;
              char* dst = buffer.data() + offset;
              for (std::size_t r = 0; r < n; ++r) {
                const T v = swap ? ByteSwap(values[begin + r]) : values[begin + r];
                std::memcpy(dst + r * stride, &v, sizeof(T));
              }
            },
            p.values);
        offset += PlyTypeSize(p.type());
      }
      out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    }
    return;
  }
  for (std::size_t r = 0; r < e.rows(); ++r) {
    for (const PlyProperty& p : e.properties()) {
      std::visit(
          [&](const auto& values) {
            if (p.is_list) {
              PutBinaryAs(buffer, p.count_type, p.offsets[r + 1] - p.offsets[r], swap);
              for (std::uint32_t i = p.offsets[r]; i < p.offsets[r + 1]; ++i) PutBinary(buffer, values[i], swap);
            } else {
              PutBinary(buffer, values[r], swap);
            }
          },
          p.values);
    }
    if (buffer.size() > (1 << 20)) {
      out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
      buffer.clear();
    }
  }
  out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
}

void WriteElementAscii(std::ostream& out, const PlyElement& e) {
  std::vector<char> buffer;
  for (std::size_t r = 0; r < e.rows(); ++r) {
    bool first = true;
    auto space = [&] {
      if (!first) buffer.push_back(' ');
      first = false;
    };
    for (const PlyProperty& p : e.properties()) {
      std::visit(
          [&](const auto& values) {
            using T = typename std::decay_t<decltype(values)>::value_type;
            using Printed = std::conditional_t<sizeof(T) == 1, int, T>;
            if (p.is_list) {
              space();
              PutAscii(buffer, p.offsets[r + 1] - p.offsets[r]);
              for (std::uint32_t i = p.offsets[r]; i < p.offsets[r + 1]; ++i) {
                space();
                PutAscii(buffer, static_cast<Printed>(values[i]));
              }
            } else {
              space();
              PutAscii(buffer, static_cast<Printed>(values[r]));
            }
          },
          p.values);
    }
    buffer.push_back('\n');
    if (buffer.size() > (1 << 20)) {
      out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
      buffer.clear();
    }
  }
  out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
}

}  // namespace

PlyData ReadPly(const fs::path& path) { return ReadPlyImpl(path, false); }
PlyData ReadPlyHeader(const fs::path& path) { return ReadPlyImpl(path, true); }

void WritePly(const fs::path& path, const PlyData& ply, PlyFormat format) {
  for (const PlyElement& e : ply.elements) {
    for (const PlyProperty& p : e.properties()) {
      const std::size_t expected = p.is_list ? p.offsets.empty() ? 0 : p.offsets.back() : e.rows();
      CCGS_CHECK(p.value_count() == expected && (!p.is_list || p.offsets.size() == e.rows() + 1),
                 path.string() << ": element '" << e.name() << "' property '" << p.name << "' has "
                               << p.value_count() << " values, expected " << expected);
    }
  }
  core::WriteStreamAtomically(path, [&](std::ostream& out) {
    WriteHeader(out, ply, format);
    for (const PlyElement& e : ply.elements) {
      if (format == PlyFormat::kAscii) {
        WriteElementAscii(out, e);
      } else {
        WriteElementBinary(out, e, format == PlyFormat::kBinaryBigEndian);
      }
    }
  });
}

void WriteSegmentedPointCloudPly(const fs::path& path, const sdk::SegmentedPointCloud& cloud) {
  const std::size_t n = cloud.size();
  CCGS_CHECK(cloud.xyz.size() == n * 3 && (cloud.rgb.empty() || cloud.rgb.size() == n * 3),
             path.string() << ": point cloud arrays disagree (" << cloud.xyz.size() << " xyz values, "
                           << cloud.rgb.size() << " rgb values, " << n << " labels)");
  std::vector<float> x(n), y(n), z(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = cloud.xyz[i * 3];
    y[i] = cloud.xyz[i * 3 + 1];
    z[i] = cloud.xyz[i * 3 + 2];
  }
  PlyElement vertex("vertex", n);
  vertex.Add("x", std::move(x)).Add("y", std::move(y)).Add("z", std::move(z));
  if (!cloud.rgb.empty()) {
    std::vector<std::uint8_t> r(n), g(n), b(n);
    for (std::size_t i = 0; i < n; ++i) {
      r[i] = cloud.rgb[i * 3];
      g[i] = cloud.rgb[i * 3 + 1];
      b[i] = cloud.rgb[i * 3 + 2];
    }
    vertex.Add("red", std::move(r)).Add("green", std::move(g)).Add("blue", std::move(b));
  }
  vertex.Add<std::int32_t>("label", cloud.labels);
  PlyData ply;
  ply.comments.push_back("labelled point cloud: label 0 = no object");
  ply.elements.push_back(std::move(vertex));
  WritePly(path, ply);
}

sdk::SegmentedPointCloud PointCloudFromVertices(const PlyElement& vertex) {
  const std::vector<float> x = vertex.GetFloat("x"), y = vertex.GetFloat("y"), z = vertex.GetFloat("z");
  sdk::SegmentedPointCloud cloud;
  const std::size_t n = vertex.rows();
  if (vertex.Has("label")) cloud.labels = vertex.GetInt("label");
  cloud.xyz.resize(n * 3);
  for (std::size_t i = 0; i < n; ++i) {
    cloud.xyz[i * 3] = x[i];
    cloud.xyz[i * 3 + 1] = y[i];
    cloud.xyz[i * 3 + 2] = z[i];
  }
  if (vertex.Has("red") && vertex.Has("green") && vertex.Has("blue")) {
    const auto r = vertex.GetInt("red"), g = vertex.GetInt("green"), b = vertex.GetInt("blue");
    cloud.rgb.resize(n * 3);
    for (std::size_t i = 0; i < n; ++i) {
      cloud.rgb[i * 3] = static_cast<std::uint8_t>(r[i]);
      cloud.rgb[i * 3 + 1] = static_cast<std::uint8_t>(g[i]);
      cloud.rgb[i * 3 + 2] = static_cast<std::uint8_t>(b[i]);
    }
  }
  return cloud;
}

sdk::SegmentedPointCloud ReadSegmentedPointCloudPly(const fs::path& path) {
  const PlyData ply = ReadPly(path);
  const PlyElement& vertex = ply.Element("vertex");
  vertex.Property("label");  // throws naming the file when the cloud has no labels
  return PointCloudFromVertices(vertex);
}

}  // namespace ccgs::io
