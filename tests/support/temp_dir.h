// A fresh folder under the system's temporary folder for one test, removed with everything in it
// when the object goes: the name carries the test's tag and the process id, so parallel test
// processes never share one.
#pragma once

#include <filesystem>
#include <string>

namespace ccgs::test_support {

class TempDir {
 public:
  // Creates <tmp>/ccgs_<tag>_<pid>_<n> (n counts the folders this process made), empty.
  explicit TempDir(const std::string& tag);
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::filesystem::path& child) const { return path_ / child; }

 private:
  std::filesystem::path path_;
};

}  // namespace ccgs::test_support
