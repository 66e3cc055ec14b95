// Per-stage timing of work queued on a device: each Lap waits for the device, then adds the time
// since the previous lap to a named stage of a core::StageTimes. With no StageTimes it does
// nothing (no synchronisation), so profiling costs nothing unless asked for.
#pragma once

#include "framework/core/timer.h"
#include "framework/render/device_array.h"

namespace ccgs::render {

class StageClock {
 public:
  StageClock(core::StageTimes* times, core::Device device) : times_(times), device_(device) {
    if (times_) {
      SynchronizeDevice(device_);
      timer_.Restart();
    }
  }
  // Starts the next stage now without counting the time since the last lap (work another clock
  // timed).
  void Restart() {
    if (!times_) return;
    SynchronizeDevice(device_);
    timer_.Restart();
  }
  void Lap(const char* stage) {
    if (!times_) return;
    SynchronizeDevice(device_);
    times_->Add(stage, timer_.Seconds());
    timer_.Restart();
  }

 private:
  core::StageTimes* times_;
  core::Device device_;
  core::Timer timer_;
};

}  // namespace ccgs::render
