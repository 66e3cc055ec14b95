// Pieces of a self-contained HTML report: escaped text, images inlined as data URIs, and plots
// drawn as inline SVG (no script, no network), so one file shows everything in any browser.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace ccgs::report {

std::string Escape(const std::string& text);

// The file's bytes as a data: URI (image/png, image/jpeg or image/svg+xml by extension). Throws
// ccgs::Error naming the file when it cannot be read.
std::string DataUri(const std::filesystem::path& file);

struct Series {
  std::string name;
  std::vector<double> x, y;
};

struct PlotOptions {
  std::string title, x_label, y_label;
  bool log_y = false;  // values <= 0 are left out on a log axis
  int width = 520, height = 260;
};

// Lines over a shared x axis, with ticks, grid and a legend.
std::string SvgLinePlot(const std::vector<Series>& series, const PlotOptions& options);

// Grouped bars: one group per category, one bar per series (series[k].y[g] is group g's value).
std::string SvgBarChart(const std::vector<std::string>& categories, const std::vector<Series>& series,
                        const PlotOptions& options);

// Evenly spaced round tick values covering [lo, hi] (about `count` of them).
std::vector<double> NiceTicks(double lo, double hi, int count);

}  // namespace ccgs::report
