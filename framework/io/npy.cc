#include "framework/io/npy.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <fstream>
#include <sstream>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/io/input_file.h"

namespace ccgs::io {
namespace fs = std::filesystem;

static_assert(std::endian::native == std::endian::little, "the npy reader assumes a little-endian host");

const char* NpyDescr(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::kFloat32: return "<f4";
    case NpyDtype::kFloat64: return "<f8";
    case NpyDtype::kInt32: return "<i4";
    case NpyDtype::kInt64: return "<i8";
    case NpyDtype::kUint8: return "|u1";
    case NpyDtype::kUint16: return "<u2";
  }
  return "?";
}

std::size_t NpyItemSize(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::kFloat32: case NpyDtype::kInt32: return 4;
    case NpyDtype::kFloat64: case NpyDtype::kInt64: return 8;
    case NpyDtype::kUint8: return 1;
    case NpyDtype::kUint16: return 2;
  }
  return 0;
}

std::int64_t NpyArray::size() const {
  std::int64_t n = 1;
  for (std::int64_t d : shape) n *= d;
  return n;
}

template <typename T>
std::vector<T> NpyArray::Values() const {
  CCGS_CHECK(dtype == NpyDtypeOf<T>(), "npy array holds " << NpyDescr(dtype) << ", not "
                                                          << NpyDescr(NpyDtypeOf<T>()));
  std::vector<T> out(static_cast<std::size_t>(size()));
  std::memcpy(out.data(), data.data(), out.size() * sizeof(T));
  return out;
}
template std::vector<float> NpyArray::Values<float>() const;
template std::vector<double> NpyArray::Values<double>() const;
template std::vector<std::int32_t> NpyArray::Values<std::int32_t>() const;
template std::vector<std::int64_t> NpyArray::Values<std::int64_t>() const;
template std::vector<std::uint8_t> NpyArray::Values<std::uint8_t>() const;
template std::vector<std::uint16_t> NpyArray::Values<std::uint16_t>() const;

namespace {
template <typename Out, typename In>
void Convert(const std::vector<std::uint8_t>& data, std::vector<Out>& out) {
  for (std::size_t i = 0; i < out.size(); ++i) {
    In v;
    std::memcpy(&v, data.data() + i * sizeof(In), sizeof(In));
    out[i] = static_cast<Out>(v);
  }
}
template <typename Out>
std::vector<Out> ConvertAll(const NpyArray& a) {
  std::vector<Out> out(static_cast<std::size_t>(a.size()));
  switch (a.dtype) {
    case NpyDtype::kFloat32: Convert<Out, float>(a.data, out); break;
    case NpyDtype::kFloat64: Convert<Out, double>(a.data, out); break;
    case NpyDtype::kInt32: Convert<Out, std::int32_t>(a.data, out); break;
    case NpyDtype::kInt64: Convert<Out, std::int64_t>(a.data, out); break;
    case NpyDtype::kUint8: Convert<Out, std::uint8_t>(a.data, out); break;
    case NpyDtype::kUint16: Convert<Out, std::uint16_t>(a.data, out); break;
  }
  return out;
}

// Value of 'key' in the header dictionary, as the raw text up to the next top-level comma.
std::string DictValue(const fs::path& path, const std::string& header, const std::string& key) {
  const std::string quoted[2] = {"'" + key + "'", "\"" + key + "\""};
  std::size_t pos = std::string::npos;
  for (const auto& q : quoted) {
    pos = header.find(q);
    if (pos != std::string::npos) {
      pos += q.size();
      break;
    }
  }
  CCGS_CHECK_INPUT(pos != std::string::npos, path.string() << ": npy header has no '" << key << "' entry");
  pos = header.find(':', pos);
  CCGS_CHECK_INPUT(pos != std::string::npos, path.string() << ": malformed npy header");
  ++pos;
  while (pos < header.size() && header[pos] == ' ') ++pos;
  int depth = 0;
  std::size_t end = pos;
  for (; end < header.size(); ++end) {
    const char c = header[end];
    if (c == '(' || c == '[') ++depth;
    if (c == ')' || c == ']') --depth;
    if ((c == ',' && depth == 0) || (c == '}' && depth <= 0)) break;
  }
  std::string value = header.substr(pos, end - pos);
  while (!value.empty() && value.back() == ' ') value.pop_back();
  return value;
}
}  // namespace

std::vector<float> NpyArray::AsFloat() const { return ConvertAll<float>(*this); }
std::vector<double> NpyArray::AsDouble() const { return ConvertAll<double>(*this); }

NpyArray ReadNpy(const fs::path& path) {
  const std::uint64_t file_size = RegularFileSize(path);
  std::ifstream in(path, std::ios::binary);
  CCGS_CHECK_INPUT(in, path.string() << ": cannot open for reading");
  char magic[8] = {};
  in.read(magic, 8);
  CCGS_CHECK_INPUT(in.gcount() == 8 && std::memcmp(magic, "\x93NUMPY", 6) == 0,
                   path.string() << ": not an npy file (bad magic)");
  const int major = static_cast<unsigned char>(magic[6]);
  CCGS_CHECK_INPUT(major >= 1 && major <= 3, path.string() << ": unsupported npy format version " << major);
  std::uint32_t header_len = 0;
  if (major == 1) {
    unsigned char len[2] = {};
    in.read(reinterpret_cast<char*>(len), 2);
    header_len = len[0] | (len[1] << 8);
  } else {
    unsigned char len[4] = {};
    in.read(reinterpret_cast<char*>(len), 4);
    header_len = len[0] | (len[1] << 8) | (len[2] << 16) | (static_cast<std::uint32_t>(len[3]) << 24);
  }
  CCGS_CHECK_INPUT(in && header_len < (1u << 24), path.string() << ": truncated npy header");
  std::string header(header_len, '\0');
  in.read(header.data(), header_len);
  CCGS_CHECK_INPUT(in.gcount() == static_cast<std::streamsize>(header_len), path.string() << ": truncated npy header");

  NpyArray array;
  std::string descr = DictValue(path, header, "descr");
  descr.erase(std::remove_if(descr.begin(), descr.end(), [](char c) { return c == '\'' || c == '"'; }), descr.end());
  if (descr == "=f4") descr = "<f4";
  if (descr == "=f8") descr = "<f8";
  if (descr == "<u1") descr = "|u1";
  bool known = false;
  for (NpyDtype d : {NpyDtype::kFloat32, NpyDtype::kFloat64, NpyDtype::kInt32, NpyDtype::kInt64, NpyDtype::kUint8,
                     NpyDtype::kUint16}) {
    if (descr == NpyDescr(d)) {
      array.dtype = d;
      known = true;
    }
  }
  CCGS_CHECK_INPUT(!(descr.size() > 1 && descr[0] == '>'),
                   path.string() << ": big-endian dtype '" << descr << "' is not supported (save it little-endian)");
  CCGS_CHECK_INPUT(known, path.string() << ": unsupported dtype '" << descr
                                        << "' (supported: <f4 <f8 <i4 <i8 |u1 <u2)");
  const std::string fortran = DictValue(path, header, "fortran_order");
  CCGS_CHECK_INPUT(fortran != "True",
                   path.string() << ": fortran-order arrays are not supported (save with np.ascontiguousarray)");
  CCGS_CHECK_INPUT(fortran == "False", path.string() << ": bad fortran_order value '" << fortran << "'");
  std::string shape = DictValue(path, header, "shape");
  CCGS_CHECK_INPUT(shape.size() >= 2 && shape.front() == '(' && shape.back() == ')',
                   path.string() << ": bad shape '" << shape << "'");
  std::stringstream dims(shape.substr(1, shape.size() - 2));
  std::string dim;
  while (std::getline(dims, dim, ',')) {
    dim.erase(std::remove(dim.begin(), dim.end(), ' '), dim.end());
    if (dim.empty()) continue;
    std::int64_t d = -1;
    std::size_t used = 0;
    try {
      d = std::stoll(dim, &used);
    } catch (...) {
      d = -1;
    }
    CCGS_CHECK_INPUT(d >= 0 && used == dim.size(), path.string() << ": bad dimension '" << dim << "' in shape " << shape);
    array.shape.push_back(d);
  }
  // The element count, checked against overflow and against the bytes the file has before any
  // allocation: a header may declare (4294967296, 4294967296, 3).
  const std::uint64_t data_offset = static_cast<std::uint64_t>(in.tellg());
  const std::uint64_t available = file_size > data_offset ? file_size - data_offset : 0;
  const std::uint64_t item = NpyItemSize(array.dtype);
  std::uint64_t elements = 1;
  bool overflow = false;
  for (const std::int64_t d : array.shape) overflow |= __builtin_mul_overflow(elements, static_cast<std::uint64_t>(d), &elements);
  CCGS_CHECK_INPUT(!overflow, path.string() << ": shape " << shape << " declares more elements than fit in 64 bits");
  const std::size_t bytes = CheckedByteCount(path, "shape " + shape, elements, item, available);
  array.data.resize(bytes);
  in.read(reinterpret_cast<char*>(array.data.data()), static_cast<std::streamsize>(bytes));
  CCGS_CHECK_INPUT(static_cast<std::size_t>(in.gcount()) == bytes,
                   path.string() << ": read failed after " << in.gcount() << " of " << bytes << " data bytes");
  // numpy writes exactly the array: more bytes mean a damaged file or one of another layout.
  CCGS_CHECK_INPUT(available == bytes, path.string() << ": " << available - bytes
                                                     << " bytes of unexpected data after the array (shape " << shape
                                                     << " needs " << bytes << ")");
  return array;
}

void WriteNpy(const fs::path& path, const NpyArray& array) {
  const std::size_t bytes = static_cast<std::size_t>(array.size()) * NpyItemSize(array.dtype);
  CCGS_CHECK(array.data.size() == bytes, path.string() << ": npy data holds " << array.data.size()
                                                       << " bytes, shape needs " << bytes);
  std::ostringstream dict;
  dict << "{'descr': '" << NpyDescr(array.dtype) << "', 'fortran_order': False, 'shape': (";
  for (std::size_t i = 0; i < array.shape.size(); ++i) {
    dict << (i ? ", " : "") << array.shape[i];
  }
  if (array.shape.size() == 1) dict << ",";
  dict << "), }";
  std::string header = dict.str();
  // Pad with spaces so magic + length + header + '\n' is a multiple of 64 bytes.
  std::size_t prefix = 10;
  std::size_t total = prefix + header.size() + 1;
  if ((total + 63) / 64 * 64 - prefix > 65535) prefix = 12;
  total = prefix + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header.push_back('\n');
  core::WriteStreamAtomically(path, [&](std::ostream& out) {
    out.write("\x93NUMPY", 6);
    const std::uint32_t len = static_cast<std::uint32_t>(header.size());
    if (prefix == 10) {
      const char v[4] = {1, 0, static_cast<char>(len & 0xFF), static_cast<char>(len >> 8)};
      out.write(v, 4);
    } else {
      const char v[6] = {2, 0, static_cast<char>(len & 0xFF), static_cast<char>((len >> 8) & 0xFF),
                         static_cast<char>((len >> 16) & 0xFF), static_cast<char>(len >> 24)};
      out.write(v, 6);
    }
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    out.write(reinterpret_cast<const char*>(array.data.data()), static_cast<std::streamsize>(array.data.size()));
  });
}

template <typename T>
void WriteNpy(const fs::path& path, const std::vector<T>& values, const std::vector<std::int64_t>& shape) {
  NpyArray array;
  array.dtype = NpyDtypeOf<T>();
  array.shape = shape;
  CCGS_CHECK(static_cast<std::int64_t>(values.size()) == array.size(),
             path.string() << ": " << values.size() << " values do not fill the shape");
  array.data.resize(values.size() * sizeof(T));
  std::memcpy(array.data.data(), values.data(), array.data.size());
  WriteNpy(path, array);
}
template void WriteNpy<float>(const fs::path&, const std::vector<float>&, const std::vector<std::int64_t>&);
template void WriteNpy<double>(const fs::path&, const std::vector<double>&, const std::vector<std::int64_t>&);
template void WriteNpy<std::int32_t>(const fs::path&, const std::vector<std::int32_t>&, const std::vector<std::int64_t>&);
template void WriteNpy<std::int64_t>(const fs::path&, const std::vector<std::int64_t>&, const std::vector<std::int64_t>&);
template void WriteNpy<std::uint8_t>(const fs::path&, const std::vector<std::uint8_t>&, const std::vector<std::int64_t>&);
template void WriteNpy<std::uint16_t>(const fs::path&, const std::vector<std::uint16_t>&, const std::vector<std::int64_t>&);

}  // namespace ccgs::io
