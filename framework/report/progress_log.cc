#include "framework/report/progress_log.h"

#include "framework/core/check.h"

namespace ccgs::report {

ProgressLog::ProgressLog(const std::filesystem::path& path) : path_(path), out_(path, std::ios::trunc) {
  CCGS_CHECK(out_, path.string() << ": cannot be written (progress log)");
}

void ProgressLog::Append(const sdk::ProgressEvent& event) {
  if (event.figures.empty()) return;
  nlohmann::json figures = nlohmann::json::object();
  for (const auto& [name, value] : event.figures) figures[name] = value;
  const nlohmann::json line = {{"step", event.step},
                               {"done", event.done},
                               {"total", event.total},
                               {"seconds", timer_.Seconds()},
                               {"figures", figures}};
  std::lock_guard lock(mutex_);
  out_ << line.dump() << '\n' << std::flush;
}

std::vector<nlohmann::json> ReadProgressLog(const std::filesystem::path& path) {
  std::vector<nlohmann::json> lines;
  std::ifstream in(path);
  std::string text;
  while (std::getline(in, text)) {
    if (in.eof()) break;  // no newline yet: the writer is still on this line
    try {
      lines.push_back(nlohmann::json::parse(text));
    } catch (const nlohmann::json::exception&) {
      // A torn line; the rest of the log is still worth plotting.
    }
  }
  return lines;
}

}  // namespace ccgs::report
