// Checks on an input file before it is read, shared by every reader: it must be a regular file
// (a folder, FIFO, device or dangling link named like a frame is an error, never skipped or
// read forever), and what it declares must fit in the bytes it has. Messages name the file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace ccgs::io {

// Throws ccgs::InputError "<path>: file not found" or "<path>: is a folder (a FIFO, a device, …),
// not a regular file" unless `path` is (or links to) a regular file.
void CheckRegularFile(const std::filesystem::path& path);
// "a folder", "a FIFO", "a character device", … ("" for a regular file, "missing" when absent).
std::string DescribeFileType(const std::filesystem::path& path);

// Size of a regular file (after CheckRegularFile).
std::uint64_t RegularFileSize(const std::filesystem::path& path);

// count * item_bytes without overflow; throws ccgs::InputError naming `path` and `field` (with
// both numbers) when the product exceeds `available` bytes — checked before anything is allocated.
std::uint64_t CheckedByteCount(const std::filesystem::path& path, const std::string& field, std::uint64_t count,
                               std::uint64_t item_bytes, std::uint64_t available);

}  // namespace ccgs::io
