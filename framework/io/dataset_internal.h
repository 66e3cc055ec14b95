// Helpers shared by the layout readers (not installed for users; included by dataset_*.cc only).
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "ccgs/sdk/types.h"

namespace ccgs::io::internal {

// Regular files in `dir` whose name starts with `prefix` and ends with one of `extensions`, with
// the integer between them, sorted by that integer (not lexicographically). Files whose middle is
// not an integer are ignored.
struct NumberedFile {
  long long number = 0;
  std::filesystem::path path;
};
std::vector<NumberedFile> ListNumbered(const std::filesystem::path& dir, const std::string& prefix,
                                       const std::vector<std::string>& extensions);

// Reads exactly 16 numbers (a 4x4 row-major matrix) from a text file; throws naming the file when
// it has a different count or a non-number.
std::array<double, 16> ReadMatrix4File(const std::filesystem::path& path);
// Parses 16 numbers from one line; throws naming `where` (file and line) otherwise.
std::array<double, 16> ParseMatrix4(const std::string& text, const std::string& where);

bool AllFinite(const std::array<double, 16>& m);
// A camera-to-world matrix must be rigid with last row 0 0 0 1; throws naming `where` otherwise.
void CheckRigid(const std::array<double, 16>& m, const std::string& where);

std::string ReadTextFile(const std::filesystem::path& path);

}  // namespace ccgs::io::internal
