// Checks that a file is an ELF shared library of this machine whose headers and segments lie
// inside the file, before the dynamic loader maps it: dlopen of a truncated library touches pages
// past the end of the file and dies of SIGBUS, taking the host with it.
#pragma once

#include <filesystem>
#include <string>

namespace ccgs::plugin {

// Empty when the file can be handed to dlopen; otherwise why not, e.g. "not an ELF file" or
// "truncated: segment 2 ends at byte 81920, the file has 40960 bytes".
std::string ElfProblem(const std::filesystem::path& file);

}  // namespace ccgs::plugin
