// Streaming writer for one fixed-layout PLY element (binary little-endian, scalar columns only):
// the header names the columns, `fill` produces the rows chunk by chunk straight from the source,
// so a million-Gaussian table is written without a column-wise copy. The complement of
// io::WritePly (which takes columns in memory) for the exporters' large tables; io::ReadPly reads
// what it writes, with the same classic type names.
#pragma once

#include <cstddef>
#include <filesystem>
#include <ostream>
#include <functional>
#include <string>
#include <vector>

#include "framework/io/ply.h"

namespace ccgs::scene {

struct PlyColumn {
  std::string name;
  io::PlyType type = io::PlyType::kFloat32;
};

// Bytes of one row.
std::size_t PlyRowBytes(const std::vector<PlyColumn>& columns);

// fill(begin, end, out) writes rows [begin, end) packed (PlyRowBytes each, little-endian) at out.
// Written atomically.
void WritePlyRows(const std::filesystem::path& path, const std::vector<std::string>& comments,
                  const std::string& element, const std::vector<PlyColumn>& columns, std::size_t rows,
                  const std::function<void(std::size_t begin, std::size_t end, char* out)>& fill);
// The same bytes to a stream (for a PLY kept in memory or written into a staged file).
void WritePlyRows(std::ostream& out, const std::vector<std::string>& comments, const std::string& element,
                  const std::vector<PlyColumn>& columns, std::size_t rows,
                  const std::function<void(std::size_t begin, std::size_t end, char* out)>& fill);

}  // namespace ccgs::scene
