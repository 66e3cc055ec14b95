// Shared by the libFuzzer harnesses: each reader takes a path, so the input is written to a file
// in a folder of this process first. A reader may refuse the input only with ccgs::Error (the
// message a user sees); any other exception, a crash, a leak or a sanitizer report is a finding.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "framework/core/check.h"
#include "framework/core/log.h"

namespace ccgs::fuzz {

// A folder for this process's files, created on first use; warnings are silenced once.
inline const std::filesystem::path& WorkDir() {
  static const std::filesystem::path dir = [] {
    core::SetLogSink([](core::LogLevel, const std::string&) {});
    const auto d = std::filesystem::temp_directory_path() / ("ccgs_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline void WriteFile(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data),
                                                                 static_cast<std::streamsize>(size));
}

inline std::filesystem::path WriteInput(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const auto path = WorkDir() / name;
  WriteFile(path, data, size);
  return path;
}

// Runs `read`; a ccgs::Error is the reader refusing the input, which is fine.
template <typename Read>
void Refusable(Read&& read) {
  try {
    read();
  } catch (const ccgs::Error&) {
  }
}

}  // namespace ccgs::fuzz
