#include "framework/core/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace ccgs::core {

ProgressReporter::ProgressReporter(Style style, std::FILE* out) : style_(style), out_(out) {
  if (style_ == Style::kAuto) style_ = ::isatty(::fileno(out_)) ? Style::kBar : Style::kLines;
}

ProgressReporter::~ProgressReporter() { Finish(); }

std::string ProgressReporter::FormatFigures(const sdk::Figures& figures) {
  std::string text;
  char buffer[96];
  for (const auto& [name, value] : figures) {
    if (std::fabs(value) >= 1e5 || value == std::floor(value))
      std::snprintf(buffer, sizeof buffer, " %s=%.0f", name.c_str(), value);
    else
      std::snprintf(buffer, sizeof buffer, " %s=%.4g", name.c_str(), value);
    text += buffer;
  }
  return text;
}

bool ProgressReporter::Report(const sdk::ProgressEvent& event) {
  if (style_ == Style::kSilent) return !stop_requested_;
  if (event.step != step_) {
    Finish();
    step_ = event.step;
    step_timer_.Restart();
    last_decile_ = -1;
  }
  const bool last = event.total > 0 && event.done >= event.total;
  const double fraction = event.total > 0 ? std::clamp(double(event.done) / event.total, 0.0, 1.0) : 0.0;
  if (style_ == Style::kBar) {
    if (!last && drawn_ && since_last_.Seconds() < 0.1) return !stop_requested_;
    const int width = 28;
    const int filled = static_cast<int>(fraction * width);
    std::string bar(filled, '#');
    bar.resize(width, '.');
    std::fprintf(out_, "\r\033[K%-10s [%s] %lld/%lld %5.1fs%s", step_.c_str(), bar.c_str(),
                 static_cast<long long>(event.done), static_cast<long long>(event.total),
                 step_timer_.Seconds(), FormatFigures(event.figures).c_str());
    drawn_ = true;
  } else {
    // Plain lines: at each tenth of the way, and at most every 5 s when the total is unknown.
    const int decile = event.total > 0 ? static_cast<int>(fraction * 10) : -1;
    const bool due = event.total > 0 ? decile != last_decile_ : since_last_.Seconds() >= 5 || !drawn_;
    if (!due) return !stop_requested_;
    last_decile_ = decile;
    std::fprintf(out_, "%s: %lld/%lld (%.1fs)%s\n", step_.c_str(), static_cast<long long>(event.done),
                 static_cast<long long>(event.total), step_timer_.Seconds(),
                 FormatFigures(event.figures).c_str());
    drawn_ = true;
  }
  std::fflush(out_);
  since_last_.Restart();
  return !stop_requested_;
}

void ProgressReporter::Finish() {
  if (style_ == Style::kBar && drawn_) std::fprintf(out_, "\n");
  drawn_ = false;
  step_.clear();
}

sdk::ProgressCallback ProgressReporter::Callback() {
  return [this](const sdk::ProgressEvent& event) { return Report(event); };
}

}  // namespace ccgs::core
