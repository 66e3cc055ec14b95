#include "tests/support/run_command.h"

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace ccgs::test_support {

CommandOutcome RunCommand(const std::string& command_line) {
  static std::atomic<int> counter{0};
  const std::filesystem::path err_file = std::filesystem::temp_directory_path() /
                                         ("ccgs_command_stderr_" + std::to_string(::getpid()) + "_" +
                                          std::to_string(counter++) + ".txt");
  CommandOutcome outcome;
  FILE* pipe = ::popen((command_line + " 2>" + err_file.string()).c_str(), "r");
  if (!pipe) return outcome;
  char buffer[4096];
  while (const std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) outcome.out.append(buffer, n);
  const int status = ::pclose(pipe);
  outcome.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream err(err_file, std::ios::binary);
  outcome.err.assign(std::istreambuf_iterator<char>(err), {});
  err.close();
  std::error_code ec;
  std::filesystem::remove(err_file, ec);
  return outcome;
}

}  // namespace ccgs::test_support
