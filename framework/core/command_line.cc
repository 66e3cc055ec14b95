#include "framework/core/command_line.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace ccgs::core {

ImageSize ParseImageSize(const std::string& text, const std::string& option, int minimum, int maximum) {
  ImageSize size;
  char x = 0;
  std::istringstream stream(text);
  const bool parsed = (stream >> size.width >> x >> size.height) && x == 'x' && stream.peek() == EOF;
  if (!parsed || size.width < minimum || size.height < minimum || size.width > maximum || size.height > maximum) {
    throw UsageError(option + " '" + text + "': expected WxH with both sides between " + std::to_string(minimum) +
                     " and " + std::to_string(maximum) + ", e.g. 320x240");
  }
  return size;
}

CommandLine::CommandLine(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) arguments_.emplace_back(argv[i]);
}

bool CommandLine::Next() {
  if (next_ >= arguments_.size()) return false;
  argument_ = arguments_[next_++];
  return true;
}

std::string CommandLine::Text() {
  if (next_ >= arguments_.size()) throw UsageError(argument_ + " needs a value");
  return arguments_[next_++];
}

long long CommandLine::ParseInteger(const std::string& text, long long minimum, long long maximum) const {
  errno = 0;
  char* end = nullptr;
  const long long value = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno == ERANGE || value < minimum || value > maximum) {
    std::ostringstream range;
    range << "an integer " << (maximum == (1LL << 62) ? ">= " + std::to_string(minimum)
                                                       : "in " + std::to_string(minimum) + ".." + std::to_string(maximum));
    throw UsageError(argument_ + " '" + text + "': expected " + range.str());
  }
  return value;
}

long long CommandLine::Integer(long long minimum, long long maximum) {
  const std::string text = Text();
  return ParseInteger(text, minimum, maximum);
}

double CommandLine::Number(double minimum, double maximum) {
  const std::string text = Text();
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(value) || value < minimum || value > maximum) {
    std::ostringstream message;
    message << argument_ << " '" << text << "': expected a number in " << minimum << ".." << maximum;
    throw UsageError(message.str());
  }
  return value;
}

ImageSize CommandLine::Size(int minimum, int maximum) { return ParseImageSize(Text(), argument_, minimum, maximum); }

std::vector<std::string> CommandLine::List() {
  std::vector<std::string> items;
  std::stringstream stream(Text());
  for (std::string item; std::getline(stream, item, ',');) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

std::vector<long long> CommandLine::IntegerList(long long minimum, long long maximum) {
  std::vector<long long> values;
  for (const std::string& item : List()) values.push_back(ParseInteger(item, minimum, maximum));
  return values;
}

std::vector<ImageSize> CommandLine::SizeList(int minimum, int maximum) {
  std::vector<ImageSize> sizes;
  for (const std::string& item : List()) sizes.push_back(ParseImageSize(item, argument_, minimum, maximum));
  return sizes;
}

void CommandLine::Unknown() const { throw UsageError("unknown argument '" + argument_ + "'"); }

bool BenchmarkFlags::Read(CommandLine& line) {
  if (line.Is("--json")) {
    json = true;
  } else if (line.Is("--threads")) {
    threads = static_cast<int>(line.Integer(1, 1024));
  } else if (line.Is("--device")) {
    device = line.Text();
  } else if (line.Is("--field")) {
    field = line.Text();
  } else if (line.Is("--cameras")) {
    cameras = line.Text();
  } else {
    return false;
  }
  return true;
}

bool BenchmarkFlags::Parse(int argc, char** argv, const std::function<void(CommandLine&)>& own) {
  CommandLine line(argc, argv);
  while (line.Next()) {
    if (line.IsHelp()) return false;
    if (!Read(line)) own(line);
  }
  Check();
  return true;
}

void BenchmarkFlags::Check() const {
  if (field.empty() != cameras.empty()) throw UsageError("--field and --cameras go together");
}

}  // namespace ccgs::core
