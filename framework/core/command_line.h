// Command-line values: the usage error every ccgs program exits 2 on, WxH sizes, and the argument
// walk of the compute core's programs (ccgs-train and the benchmarks, which build on machines
// without CLI11; the `ccgs` tool parses with CLI11 and shares the usage error and the sizes).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "framework/core/check.h"

namespace ccgs::core {

// A bad command line: the program exits with 2 (usage error) instead of 1. The message names the
// option as the user typed it.
class UsageError : public InputError {
 public:
  using InputError::InputError;
};

struct ImageSize {
  int width = 0;
  int height = 0;
};

// "320x240" -> {320, 240}. Throws UsageError naming the option when the text is not WxH with both
// sides between `minimum` and `maximum`.
ImageSize ParseImageSize(const std::string& text, const std::string& option, int minimum = 1, int maximum = 16384);

// The arguments of a program, walked in order:
//
//   CommandLine line(argc, argv);
//   while (line.Next()) {
//     if (line.Is("--json")) json = true;
//     else if (line.Is("--views")) views = line.Integer(1);
//     else line.Unknown();
//   }
//
// Every problem (a flag without its value, a malformed or out-of-range number, an unknown flag)
// throws UsageError naming the flag and what it got.
class CommandLine {
 public:
  CommandLine(int argc, char** argv);

  // Moves to the next argument; false after the last.
  bool Next();
  // The current argument, and whether it is `name`.
  const std::string& argument() const { return argument_; }
  bool Is(const char* name) const { return argument_ == name; }
  // Whether the current argument is a flag (starts with '-') rather than a positional value.
  bool IsFlag() const { return !argument_.empty() && argument_[0] == '-'; }

  // The value that follows the current flag (consumed).
  std::string Text();
  // ... as an integer in [minimum, maximum].
  long long Integer(long long minimum, long long maximum = 1LL << 62);
  // ... as a finite number in [minimum, maximum].
  double Number(double minimum, double maximum);
  // ... as WxH.
  ImageSize Size(int minimum = 1, int maximum = 16384);
  // ... as a comma-separated list (empty items dropped), of texts, integers or sizes.
  std::vector<std::string> List();
  std::vector<long long> IntegerList(long long minimum, long long maximum = 1LL << 62);
  std::vector<ImageSize> SizeList(int minimum = 1, int maximum = 16384);

  // Whether the current argument asks for the usage (--help or -h).
  bool IsHelp() const { return Is("--help") || Is("-h"); }

  // Throws UsageError "unknown argument 'X'".
  [[noreturn]] void Unknown() const;

 private:
  long long ParseInteger(const std::string& text, long long minimum, long long maximum) const;

  std::vector<std::string> arguments_;
  std::size_t next_ = 0;
  std::string argument_;
};

// The flags every compute-core benchmark takes: --json, --threads N, --device D, and a user's field
// with its cameras (--field FIELD.ply --cameras CAMERAS.json, both or neither).
struct BenchmarkFlags {
  bool json = false;
  int threads = 0;  // 0: the process default (core::ThreadCount)
  std::string device = "cpu";
  std::string field, cameras;

  // Reads the current argument (and its value) when it is one of these; false when it is not.
  bool Read(CommandLine& line);
  // Walks a benchmark's arguments: these flags are read here, every other argument goes to
  // `own(line)` (which calls line.Unknown() for one it does not know), then Check(). Returns false,
  // at once, when --help or -h asks for the usage. Throws UsageError.
  bool Parse(int argc, char** argv, const std::function<void(CommandLine&)>& own);
  // Throws UsageError unless --field and --cameras are both given or both left out.
  void Check() const;
};

}  // namespace ccgs::core
