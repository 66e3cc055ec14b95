// Atomic output: write to a temporary name beside the target and rename when complete, so a failed
// or interrupted run never leaves a half-written file that looks whole.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>

namespace ccgs::core {

// A temporary path in the same folder as `target`, keeping its extension (writers such as image
// encoders choose the format by extension): dir/.name.tmp-<pid>-<n>.ext
std::filesystem::path TemporaryPathFor(const std::filesystem::path& target);

// Calls write(temporary_path) and renames the result onto target. Throws, after removing the
// temporary, when write throws or leaves no file. The target's folder must exist.
void WriteFileAtomically(const std::filesystem::path& target,
                         const std::function<void(const std::filesystem::path&)>& write);

// Same, for writers that produce a byte stream.
void WriteStreamAtomically(const std::filesystem::path& target,
                           const std::function<void(std::ostream&)>& write, bool binary = true);

// Creates `dir` (and parents); throws naming the folder when it cannot be created or written.
void EnsureWritableDirectory(const std::filesystem::path& dir);

}  // namespace ccgs::core
