#include "framework/core/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <system_error>

#include "framework/core/check.h"

namespace ccgs::core {
namespace fs = std::filesystem;

fs::path TemporaryPathFor(const fs::path& target) {
  static std::atomic<int> counter{0};
  const std::string name = "." + target.stem().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                           std::to_string(counter++) + target.extension().string();
  return target.parent_path() / name;
}

void WriteFileAtomically(const fs::path& target, const std::function<void(const fs::path&)>& write) {
  const fs::path parent = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  CCGS_CHECK_INPUT(fs::is_directory(parent), target.string() << ": output folder " << parent.string()
                                                             << " does not exist");
  const fs::path temporary = TemporaryPathFor(target);
  try {
    write(temporary);
    CCGS_CHECK(fs::exists(temporary), target.string() << ": the writer produced no file");
    std::error_code ec;
    fs::rename(temporary, target, ec);
    CCGS_CHECK(!ec, target.string() << ": cannot move the finished file into place: " << ec.message());
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
}

void WriteStreamAtomically(const fs::path& target, const std::function<void(std::ostream&)>& write,
                           bool binary) {
  WriteFileAtomically(target, [&](const fs::path& temporary) {
    std::ofstream out(temporary, binary ? std::ios::binary : std::ios::out);
    CCGS_CHECK_INPUT(out, target.string() << ": cannot open for writing");
    write(out);
    out.flush();
    CCGS_CHECK(out.good(), target.string() << ": write failed (disk full?)");
  });
}

void EnsureWritableDirectory(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  CCGS_CHECK_INPUT(!ec && fs::is_directory(dir),
                   dir.string() << ": cannot create output folder" << (ec ? ": " + ec.message() : ""));
  CCGS_CHECK_INPUT(::access(dir.c_str(), W_OK) == 0, dir.string() << ": output folder is not writable");
}

}  // namespace ccgs::core
