// Status and progress types for calls across the plugin boundary, where no exception may pass.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace ccgs::sdk {

// Result of a stage call: ok, or a message saying what went wrong (naming the file or option at fault).
class Status {
 public:
  Status() = default;
  static Status Ok() { return Status(); }
  static Status Error(std::string message) { return Status(std::move(message)); }
  bool ok() const { return !failed_; }
  const std::string& message() const { return message_; }

 private:
  explicit Status(std::string message) : failed_(true), message_(std::move(message)) {}
  bool failed_ = false;
  std::string message_;
};

// Named figures a stage reports (losses, counts, timings), in the order it wants them shown.
using Figures = std::vector<std::pair<std::string, double>>;

// A progress report from a long-running step.
struct ProgressEvent {
  std::string step;      // what is being done, e.g. "segment" or "optimise"
  std::int64_t done = 0;
  std::int64_t total = 0;  // 0 when unknown
  Figures figures;       // current values worth showing (loss, Gaussian count …)
};

// Called by stages as they go. Returning false asks the stage to stop early and return what it has.
using ProgressCallback = std::function<bool(const ProgressEvent&)>;

// What a stage did, for the run's closing summary.
struct StageSummary {
  std::string brief;         // one line for humans
  Figures figures;           // machine-readable figures
  bool stopped_early = false;
};

// Calls the callback when one is set; a missing callback means "keep going".
inline bool ReportProgress(const ProgressCallback& callback, const ProgressEvent& event) {
  return callback ? callback(event) : true;
}

}  // namespace ccgs::sdk
