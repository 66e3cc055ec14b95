#include "framework/scene/ply_stream.h"

#include <algorithm>
#include <bit>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"

namespace ccgs::scene {

std::size_t PlyRowBytes(const std::vector<PlyColumn>& columns) {
  std::size_t bytes = 0;
  for (const auto& c : columns) bytes += io::PlyTypeSize(c.type);
  return bytes;
}

void WritePlyRows(std::ostream& out, const std::vector<std::string>& comments, const std::string& element,
                  const std::vector<PlyColumn>& columns, std::size_t rows,
                  const std::function<void(std::size_t, std::size_t, char*)>& fill) {
  static_assert(std::endian::native == std::endian::little, "WritePlyRows writes host order as little-endian");
  CCGS_CHECK(!columns.empty(), "a PLY element with no columns to write");
  const std::size_t stride = PlyRowBytes(columns);
  out << "ply\nformat binary_little_endian 1.0\n";
  for (const auto& comment : comments) out << "comment " << comment << "\n";
  out << "element " << element << " " << rows << "\n";
  for (const auto& c : columns) out << "property " << io::PlyTypeName(c.type) << " " << c.name << "\n";
  out << "end_header\n";
  const std::size_t chunk = std::max<std::size_t>(1, (std::size_t{1} << 20) / stride);
  std::vector<char> buffer(chunk * stride);
  for (std::size_t begin = 0; begin < rows; begin += chunk) {
    const std::size_t end = std::min(rows, begin + chunk);
    fill(begin, end, buffer.data());
    out.write(buffer.data(), static_cast<std::streamsize>((end - begin) * stride));
  }
}

void WritePlyRows(const std::filesystem::path& path, const std::vector<std::string>& comments,
                  const std::string& element, const std::vector<PlyColumn>& columns, std::size_t rows,
                  const std::function<void(std::size_t, std::size_t, char*)>& fill) {
  CCGS_CHECK(!columns.empty(), path.string() << ": no columns to write");
  core::WriteStreamAtomically(path, [&](std::ostream& out) { WritePlyRows(out, comments, element, columns, rows, fill); });
}

}  // namespace ccgs::scene
