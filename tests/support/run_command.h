// A command line run through the shell as a user would type it, with its exit code, stdout and
// stderr kept apart: what the tests that drive the `ccgs` tool check.
#pragma once

#include <string>

namespace ccgs::test_support {

struct CommandOutcome {
  int exit_code = -1;  // -1 when the shell could not start it or a signal ended it
  std::string out;     // stdout
  std::string err;     // stderr
};

// Runs `command_line` with /bin/sh. stderr goes through a file of this process's own (ctest runs
// test cases as parallel processes), removed afterwards.
CommandOutcome RunCommand(const std::string& command_line);

}  // namespace ccgs::test_support
