// Wall-clock stopwatch and the process's peak resident memory, for summaries and benchmarks.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ccgs::core {

class Timer {
 public:
  Timer() : start_(std::chrono::steady_clock::now()) {}
  void Restart() { start_ = std::chrono::steady_clock::now(); }
  double Seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  double Milliseconds() const { return Seconds() * 1e3; }

 private:
  std::chrono::steady_clock::time_point start_;
};

// Seconds per named stage, summed over calls, in first-seen order: the per-stage split of an
// iteration that benchmarks report.
class StageTimes {
 public:
  void Add(std::string_view stage, double seconds) {
    for (auto& [name, total] : totals_) {
      if (name == stage) {
        total += seconds;
        return;
      }
    }
    totals_.emplace_back(std::string(stage), seconds);
  }
  const std::vector<std::pair<std::string, double>>& totals() const { return totals_; }
  void Clear() { totals_.clear(); }

 private:
  std::vector<std::pair<std::string, double>> totals_;
};

// Peak resident set size of this process so far, in bytes (0 where unknown).
std::int64_t PeakMemoryBytes();

}  // namespace ccgs::core
