// NumPy .npy files (format versions 1, 2 and 3): the exchange form for pointmaps, confidences and
// other dense arrays. Little-endian, C-order arrays of float32, float64, int32, int64, uint8 and
// uint16 are read and written; anything else is refused with a message naming the file.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace ccgs::io {

enum class NpyDtype { kFloat32, kFloat64, kInt32, kInt64, kUint8, kUint16 };

// "<f4", "<f8", "<i4", "<i8", "|u1", "<u2"
const char* NpyDescr(NpyDtype dtype);
std::size_t NpyItemSize(NpyDtype dtype);

template <typename T>
constexpr NpyDtype NpyDtypeOf();
template <> constexpr NpyDtype NpyDtypeOf<float>() { return NpyDtype::kFloat32; }
template <> constexpr NpyDtype NpyDtypeOf<double>() { return NpyDtype::kFloat64; }
template <> constexpr NpyDtype NpyDtypeOf<std::int32_t>() { return NpyDtype::kInt32; }
template <> constexpr NpyDtype NpyDtypeOf<std::int64_t>() { return NpyDtype::kInt64; }
template <> constexpr NpyDtype NpyDtypeOf<std::uint8_t>() { return NpyDtype::kUint8; }
template <> constexpr NpyDtype NpyDtypeOf<std::uint16_t>() { return NpyDtype::kUint16; }

// An array as read from a file: its element type, shape and raw little-endian data.
struct NpyArray {
  NpyDtype dtype = NpyDtype::kFloat32;
  std::vector<std::int64_t> shape;  // empty = a scalar (one element)
  std::vector<std::uint8_t> data;   // element count * item size bytes, C order

  std::int64_t size() const;  // element count
  // The data as elements of T; throws when T is not the stored dtype.
  template <typename T>
  std::vector<T> Values() const;
  // The data converted to float / double (from any supported dtype).
  std::vector<float> AsFloat() const;
  std::vector<double> AsDouble() const;
};

// Reads an .npy file; throws ccgs::InputError naming the file for a bad magic, an unsupported
// version, fortran order, a dtype outside the list, a shape/data-size mismatch or truncated data.
NpyArray ReadNpy(const std::filesystem::path& path);

// Writes an .npy file (version 1 header, 2 when the header needs it) atomically.
void WriteNpy(const std::filesystem::path& path, const NpyArray& array);

template <typename T>
void WriteNpy(const std::filesystem::path& path, const std::vector<T>& values,
              const std::vector<std::int64_t>& shape);

}  // namespace ccgs::io
