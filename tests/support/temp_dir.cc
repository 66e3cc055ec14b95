#include "tests/support/temp_dir.h"

#include <unistd.h>

#include <atomic>
#include <system_error>

namespace ccgs::test_support {

TempDir::TempDir(const std::string& tag) {
  static std::atomic<int> counter{0};
  path_ = std::filesystem::temp_directory_path() /
          ("ccgs_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ignored;  // a test that failed half-way may leave files it cannot remove
  std::filesystem::remove_all(path_, ignored);
}

}  // namespace ccgs::test_support
