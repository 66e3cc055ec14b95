// Checks that a file is an ELF shared library of this machine whose headers and segments lie
// inside the file, before the dynamic loader maps it: dlopen of a truncated library touches pages
// past the end of the file and dies of SIGBUS, taking the host with it.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace ccgs::plugin {

// Empty when the file can be handed to dlopen; otherwise why not, e.g. "not an ELF file" or
// "truncated: segment 2 ends at byte 81920, the file has 40960 bytes".
std::string ElfProblem(const std::filesystem::path& file);

// The symbols a plugin library exports (defined, global or weak, default visibility, in its
// dynamic symbol table) that belong neither to the SDK's entry point, the ELF boundary markers,
// the C++ standard library nor the ccgs namespaces: typically a static library linked in without
// -Wl,--exclude-libs,ALL (zlib's crc32, say), whose calls the host's own copy of that library can
// then replace. Names as in the table (mangled); empty when there are none, and for a file that
// is not a 64-bit ELF file with a readable section table. Reads only the tables it needs.
std::vector<std::string> ForeignExports(const std::filesystem::path& file);

}  // namespace ccgs::plugin
