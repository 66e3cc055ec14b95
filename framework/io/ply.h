// PLY files as tables of named, typed columns: one PlyElement per element ("vertex", "face" …),
// one PlyProperty per property, scalar or list. Used for 3DGS splat files, labelled point clouds
// and meshes. Reads binary (little- and big-endian) and ASCII; writes binary little-endian (or
// ASCII) with the classic type names (char uchar short ushort int uint float double) that the
// web viewers require. Properties are looked up by name.
//
//   io::PlyElement vertex("vertex", n);
//   vertex.Add("x", xs).Add("y", ys).Add("z", zs).Add<std::int32_t>("label", labels);
//   io::PlyData ply;
//   ply.elements.push_back(std::move(vertex));
//   io::WritePly("cloud.ply", ply);
//   const auto labels = io::ReadPly("cloud.ply").Element("vertex").GetInt("label");
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "ccgs/sdk/types.h"

namespace ccgs::io {

// The order matches PlyValues' alternatives.
enum class PlyType : std::uint8_t { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

const char* PlyTypeName(PlyType type);  // classic names: "char", "uchar", … "float", "double"
std::size_t PlyTypeSize(PlyType type);

template <typename T>
constexpr PlyType PlyTypeOf();
template <> constexpr PlyType PlyTypeOf<std::int8_t>() { return PlyType::kInt8; }
template <> constexpr PlyType PlyTypeOf<std::uint8_t>() { return PlyType::kUint8; }
template <> constexpr PlyType PlyTypeOf<std::int16_t>() { return PlyType::kInt16; }
template <> constexpr PlyType PlyTypeOf<std::uint16_t>() { return PlyType::kUint16; }
template <> constexpr PlyType PlyTypeOf<std::int32_t>() { return PlyType::kInt32; }
template <> constexpr PlyType PlyTypeOf<std::uint32_t>() { return PlyType::kUint32; }
template <> constexpr PlyType PlyTypeOf<float>() { return PlyType::kFloat32; }
template <> constexpr PlyType PlyTypeOf<double>() { return PlyType::kFloat64; }

using PlyValues = std::variant<std::vector<std::int8_t>, std::vector<std::uint8_t>, std::vector<std::int16_t>,
                               std::vector<std::uint16_t>, std::vector<std::int32_t>, std::vector<std::uint32_t>,
                               std::vector<float>, std::vector<double>>;

struct PlyProperty {
  std::string name;
  PlyValues values;  // scalar: one value per row; list: every row's items, concatenated
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;  // list only: type of the per-row item count
  std::vector<std::uint32_t> offsets;    // list only: row r holds items [offsets[r], offsets[r + 1])

  PlyType type() const { return static_cast<PlyType>(values.index()); }
  std::size_t value_count() const;
};

class PlyElement {
 public:
  PlyElement() = default;
  PlyElement(std::string name, std::size_t rows) : name_(std::move(name)), rows_(rows) {}

  const std::string& name() const { return name_; }
  std::size_t rows() const { return rows_; }
  // Where the element came from, for messages ("cloud.ply"); empty for an element built in memory.
  const std::string& source() const { return source_; }
  void set_source(std::string source) { source_ = std::move(source); }

  // Appends a scalar property; throws when the length differs from rows() or the name is taken.
  template <typename T>
  PlyElement& Add(std::string name, std::vector<T> values);
  // Appends a list property with the same item count in every row (e.g. 3 for triangles).
  template <typename T>
  PlyElement& AddList(std::string name, std::vector<T> values, std::size_t items_per_row,
                      PlyType count_type = PlyType::kUint8);
  // Appends a general list property: row r holds values[offsets[r] .. offsets[r + 1]).
  template <typename T>
  PlyElement& AddList(std::string name, std::vector<T> values, std::vector<std::uint32_t> offsets,
                      PlyType count_type = PlyType::kUint8);
  // Appends a property built elsewhere (checked like the others).
  PlyElement& AddProperty(PlyProperty property);

  bool Has(std::string_view name) const;
  // Throws naming the element, the source and the property when it is absent.
  const PlyProperty& Property(std::string_view name) const;
  // The stored values when the stored type is exactly T; throws otherwise.
  template <typename T>
  const std::vector<T>& Get(std::string_view name) const;
  // The values converted from whatever type is stored.
  std::vector<float> GetFloat(std::string_view name) const;
  std::vector<double> GetDouble(std::string_view name) const;
  std::vector<std::int32_t> GetInt(std::string_view name) const;

  const std::vector<PlyProperty>& properties() const { return properties_; }
  std::vector<PlyProperty>& properties() { return properties_; }

 private:
  std::string name_;
  std::size_t rows_ = 0;
  std::string source_;
  std::vector<PlyProperty> properties_;
};

enum class PlyFormat { kBinaryLittleEndian, kBinaryBigEndian, kAscii };

struct PlyData {
  PlyFormat format = PlyFormat::kBinaryLittleEndian;  // as read; WritePly takes its own argument
  std::vector<std::string> comments;
  std::vector<PlyElement> elements;

  bool Has(std::string_view element) const;
  // Throws naming the element (and the file it was read from) when absent.
  const PlyElement& Element(std::string_view element) const;
  PlyElement& Element(std::string_view element);
};

// Reads a PLY file. Throws ccgs::InputError naming the file for a bad header, an unknown type,
// truncated data or malformed ASCII values.
PlyData ReadPly(const std::filesystem::path& path);
// Reads only the header (elements and properties with their types, no values): cheap look-ups.
PlyData ReadPlyHeader(const std::filesystem::path& path);

// Writes atomically. Throws when a property's length does not match its element.
void WritePly(const std::filesystem::path& path, const PlyData& ply,
              PlyFormat format = PlyFormat::kBinaryLittleEndian);

// Labelled point clouds: `x y z` float, `red green blue` uchar (when rgb is not empty), `label` int.
void WriteSegmentedPointCloudPly(const std::filesystem::path& path, const sdk::SegmentedPointCloud& cloud);
// Reads x y z, optional red green blue, and `label` (any integer or float type; missing = error).
sdk::SegmentedPointCloud ReadSegmentedPointCloudPly(const std::filesystem::path& path);
// The same from an element already read; `labels` stays empty when the vertex has no `label`.
sdk::SegmentedPointCloud PointCloudFromVertices(const PlyElement& vertex);

}  // namespace ccgs::io
