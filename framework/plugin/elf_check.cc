#include "framework/plugin/elf_check.h"

#include <elf.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <string_view>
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

// The outermost namespace of a mangled C++ name ("std", "ccgs", ...), "" when it has none (a
// global function) or is not a C++ name. Special names (typeinfo, vtables, guard variables) are
// looked through to the type or variable they are of.
std::string_view OutermostNamespace(std::string_view name) {
  if (!name.starts_with("_Z")) return {};
  name.remove_prefix(2);
  for (const std::string_view special : {"TI", "TS", "TV", "TT", "GV", "Th", "Tv", "TC"}) {
    if (name.starts_with(special)) {
      name.remove_prefix(2);
      break;
    }
  }
  if (name.starts_with('N')) name.remove_prefix(1);
  while (!name.empty() && (name.front() == 'r' || name.front() == 'V' || name.front() == 'K' || name.front() == 'R' ||
                           name.front() == 'O')) {
    name.remove_prefix(1);
  }
  // St is std::, and Sa Sb Ss Si So Sd are std:: abbreviations (allocator, basic_string, ...).
  if (name.size() >= 2 && name[0] == 'S' && std::string_view("tabsiod").find(name[1]) != std::string_view::npos) {
    return "std";
  }
  std::size_t length = 0, digits = 0;
  while (digits < name.size() && name[digits] >= '0' && name[digits] <= '9') length = length * 10 + (name[digits++] - '0');
  if (digits == 0 || length == 0 || digits + length > name.size()) return {};
  return name.substr(digits, length);
}

bool OursOrTheStandardLibrarys(std::string_view mangled) {
  const std::string_view space = OutermostNamespace(mangled);
  return space == "std" || space == "__gnu_cxx" || space == "__cxxabiv1" || space == "ccgs";
}

}  // namespace

std::vector<std::string> ForeignExports(const std::filesystem::path& file) {
  std::vector<std::string> foreign;
  // Only the ELF header, the section headers and the dynamic symbol table with its strings are
  // read; every range is checked against the file's size first.
  std::ifstream in(file, std::ios::binary);
  if (!in) return foreign;
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::uint64_t>(in.tellg());
  const auto read = [&](std::uint64_t offset, std::uint64_t length, void* to) {
    if (offset > size || length > size - offset) return false;
    in.seekg(static_cast<std::streamoff>(offset));
    return static_cast<bool>(in.read(static_cast<char*>(to), static_cast<std::streamsize>(length)));
  };
  Elf64_Ehdr header{};
  if (!read(0, sizeof header, &header) || std::memcmp(header.e_ident, ELFMAG, SELFMAG) != 0 ||
      header.e_ident[EI_CLASS] != ELFCLASS64 || header.e_shentsize != sizeof(Elf64_Shdr)) {
    return foreign;
  }
  std::vector<Elf64_Shdr> sections(header.e_shnum);
  if (!read(header.e_shoff, sections.size() * sizeof(Elf64_Shdr), sections.data())) return foreign;
  for (const Elf64_Shdr& table : sections) {
    if (table.sh_type != SHT_DYNSYM || table.sh_entsize != sizeof(Elf64_Sym) || table.sh_link >= sections.size()) continue;
    const Elf64_Shdr& strings_section = sections[table.sh_link];
    std::vector<Elf64_Sym> symbols(table.sh_size / sizeof(Elf64_Sym));
    std::vector<char> strings(strings_section.sh_size);
    if (!read(table.sh_offset, symbols.size() * sizeof(Elf64_Sym), symbols.data()) ||
        !read(strings_section.sh_offset, strings.size(), strings.data())) {
      continue;
    }
    for (std::size_t k = 1; k < symbols.size(); ++k) {
      const Elf64_Sym& symbol = symbols[k];
      const int binding = ELF64_ST_BIND(symbol.st_info), type = ELF64_ST_TYPE(symbol.st_info);
      if (symbol.st_shndx == SHN_UNDEF || (binding != STB_GLOBAL && binding != STB_WEAK) ||
          ELF64_ST_VISIBILITY(symbol.st_other) != STV_DEFAULT || (type != STT_FUNC && type != STT_OBJECT) ||
          symbol.st_name >= strings.size()) {
        continue;
      }
      const char* name = strings.data() + symbol.st_name;
      if (std::memchr(name, '\0', strings.size() - symbol.st_name) == nullptr) continue;
      const std::string plain(name);
      if (plain == "ccgs_plugin_descriptor" || plain == "_init" || plain == "_fini" || plain == "_edata" ||
          plain == "_end" || plain == "__bss_start" || OursOrTheStandardLibrarys(plain)) {
        continue;
      }
      foreign.push_back(plain);
    }
  }
  std::sort(foreign.begin(), foreign.end());
  return foreign;
}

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
