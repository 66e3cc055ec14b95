#include "framework/plugin/elf_check.h"

#include <elf.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <vector>

namespace ccgs::plugin {
namespace {

#if defined(__x86_64__)
constexpr int kMachine = EM_X86_64;
#elif defined(__aarch64__)
constexpr int kMachine = EM_AARCH64;
#else
constexpr int kMachine = -1;  // not checked
#endif

std::string Ends(const char* what, std::uint64_t index, std::uint64_t end, std::uint64_t size) {
  return "truncated: " + std::string(what) + (index == ~0ull ? "" : " " + std::to_string(index)) + " ends at byte " +
         std::to_string(end) + ", the file has " + std::to_string(size) + " bytes";
}

}  // namespace

std::string ElfProblem(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::string("cannot be read: ") + std::strerror(errno);
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::uint64_t>(in.tellg());
  in.seekg(0);
  Elf64_Ehdr header{};
  if (size < EI_NIDENT || !in.read(reinterpret_cast<char*>(header.e_ident), EI_NIDENT) ||
      std::memcmp(header.e_ident, ELFMAG, SELFMAG) != 0) {
    return "not an ELF file";
  }
  if (header.e_ident[EI_CLASS] != ELFCLASS64 || header.e_ident[EI_DATA] != ELFDATA2LSB) {
    return "an ELF file for another architecture (not 64-bit little-endian)";
  }
  if (size < sizeof header) return Ends("the ELF header", ~0ull, sizeof header, size);
  in.seekg(0);
  in.read(reinterpret_cast<char*>(&header), sizeof header);
  if (header.e_type != ET_DYN) return "an ELF file that is not a shared library";
  if (kMachine >= 0 && header.e_machine != kMachine) {
    return "an ELF shared library for another machine (e_machine " + std::to_string(header.e_machine) + ")";
  }
  if (header.e_phentsize != sizeof(Elf64_Phdr) || header.e_phnum == 0) return "an ELF file without program headers";
  const std::uint64_t table_end = header.e_phoff + std::uint64_t(header.e_phnum) * sizeof(Elf64_Phdr);
  if (header.e_phoff > size || table_end > size) return Ends("the program header table", ~0ull, table_end, size);
  std::vector<Elf64_Phdr> segments(header.e_phnum);
  in.seekg(static_cast<std::streamoff>(header.e_phoff));
  in.read(reinterpret_cast<char*>(segments.data()), static_cast<std::streamsize>(segments.size() * sizeof(Elf64_Phdr)));
  if (!in) return "cannot read the program headers";
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const Elf64_Phdr& s = segments[i];
    if (s.p_type != PT_LOAD && s.p_type != PT_DYNAMIC) continue;
    const std::uint64_t end = s.p_offset + s.p_filesz;
    if (end < s.p_offset || end > size) return Ends("segment", i, end, size);
  }
  if (header.e_shnum > 0) {
    const std::uint64_t sections_end = header.e_shoff + std::uint64_t(header.e_shnum) * header.e_shentsize;
    if (sections_end > size) return Ends("the section header table", ~0ull, sections_end, size);
  }
  return {};
}

}  // namespace ccgs::plugin
