// The one progress reporter every long-running step uses: a redrawn bar on a terminal, plain
// throttled lines otherwise (logs, CI). Stages see it only as an sdk::ProgressCallback.
#pragma once

#include <cstdio>
#include <string>

#include "ccgs/sdk/status.h"
#include "framework/core/timer.h"

namespace ccgs::core {

class ProgressReporter {
 public:
  enum class Style { kAuto, kBar, kLines, kSilent };
  // Writes to `out` (stderr by default); kAuto picks a bar when `out` is a terminal.
  explicit ProgressReporter(Style style = Style::kAuto, std::FILE* out = stderr);
  ~ProgressReporter();

  // Shows the event (throttled); returns false once RequestStop() was called.
  bool Report(const sdk::ProgressEvent& event);
  // Ends the current step's bar/line with a final figure.
  void Finish();
  void RequestStop() { stop_requested_ = true; }

  // A callback bound to this reporter (it must outlive the callback).
  sdk::ProgressCallback Callback();

  static std::string FormatFigures(const sdk::Figures& figures);

 private:
  Style style_;
  std::FILE* out_;
  std::string step_;
  Timer since_last_;
  Timer step_timer_;
  bool drawn_ = false;
  bool stop_requested_ = false;
  int last_decile_ = -1;
};

}  // namespace ccgs::core
