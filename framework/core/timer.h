// Wall-clock stopwatch and the process's peak resident memory, for summaries and benchmarks.
#pragma once

#include <chrono>
#include <cstdint>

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

// Peak resident set size of this process so far, in bytes (0 where unknown).
std::int64_t PeakMemoryBytes();

}  // namespace ccgs::core
