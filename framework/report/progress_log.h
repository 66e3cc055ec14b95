// The progress a run writes while it goes: one JSON line per progress report that carries figures
// (the optimiser's loss terms and Gaussian count every `progress_interval` iterations), appended
// and flushed as it comes, so the report's plots, and anyone watching a run that is still going,
// read the same file:
//   {"step": "optimise", "done": 500, "total": 3000, "seconds": 12.5,
//    "figures": {"loss": 0.12, "l1": 0.05, "l2d": 0.4, "l3d": 0.3, "plane": 0.01, "gaussians": 81234}}
// It is a log, not a result: it grows in place instead of being written under a temporary name.
#pragma once

#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <vector>

#include "ccgs/sdk/status.h"
#include "framework/core/timer.h"

namespace ccgs::report {

class ProgressLog {
 public:
  // Starts the file afresh (the folder must exist). Throws ccgs::Error naming the file.
  explicit ProgressLog(const std::filesystem::path& path);
  // Appends the event when it carries figures; events without figures (counters) are skipped.
  void Append(const sdk::ProgressEvent& event);

 private:
  std::filesystem::path path_;
  std::ofstream out_;
  core::Timer timer_;
  std::mutex mutex_;  // stages may report from worker threads
};

// Every complete line of a progress log (a line being written when it is read is skipped).
// A missing file gives an empty list.
std::vector<nlohmann::json> ReadProgressLog(const std::filesystem::path& path);

}  // namespace ccgs::report
