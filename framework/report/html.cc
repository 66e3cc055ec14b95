#include "framework/report/html.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>

#include "framework/core/check.h"

namespace ccgs::report {
namespace {

const char* kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"};

std::string Number(double v) {
  char text[32];
  const double a = std::fabs(v);
  if (a != 0 && (a < 1e-3 || a >= 1e6)) std::snprintf(text, sizeof text, "%.1e", v);
  else std::snprintf(text, sizeof text, "%.4g", v);
  return text;
}

std::string Base64(const std::string& bytes) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    for (int s = 18; s >= 0; s -= 6) out.push_back(table[(v >> s) & 63]);
  }
  if (i < bytes.size()) {
    unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    out.push_back(table[(v >> 18) & 63]);
    out.push_back(table[(v >> 12) & 63]);
    out.push_back(i + 1 < bytes.size() ? table[(v >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

// The frame every plot shares: axes, ticks, grid, labels. Maps data to pixels.
struct Frame {
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  bool log_y = false;
  int left = 62, right = 130, top = 28, bottom = 40, width = 520, height = 260;
  double X(double x) const { return left + (x - x0) / (x1 - x0) * (width - left - right); }
  double Y(double y) const {
    const double v = log_y ? std::log10(y) : y;
    return height - bottom - (v - y0) / (y1 - y0) * (height - top - bottom);
  }
};

std::string Axes(const Frame& f, const PlotOptions& o, bool x_ticks) {
  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"plot\" width=\"" << o.width << "\" height=\"" << o.height
      << "\" viewBox=\"0 0 " << o.width << " " << o.height << "\" font-family=\"sans-serif\" font-size=\"11\">"
      << "<title>" << Escape(o.title) << "</title>"
      << "<text x=\"" << f.left << "\" y=\"16\" font-size=\"13\" font-weight=\"bold\">" << Escape(o.title) << "</text>";
  const double plot_bottom = f.height - f.bottom, plot_right = f.width - f.right;
  for (const double t : NiceTicks(f.y0, f.y1, 5)) {
    const double y = f.log_y ? f.Y(std::pow(10.0, t)) : f.Y(t);
    svg << "<line x1=\"" << f.left << "\" x2=\"" << plot_right << "\" y1=\"" << y << "\" y2=\"" << y
        << "\" stroke=\"#ddd\"/><text x=\"" << f.left - 4 << "\" y=\"" << y + 4 << "\" text-anchor=\"end\">"
        << (f.log_y ? Number(std::pow(10.0, t)) : Number(t)) << "</text>";
  }
  if (x_ticks) {
    for (const double t : NiceTicks(f.x0, f.x1, 6)) {
      svg << "<line x1=\"" << f.X(t) << "\" x2=\"" << f.X(t) << "\" y1=\"" << plot_bottom << "\" y2=\"" << plot_bottom + 4
          << "\" stroke=\"#444\"/><text x=\"" << f.X(t) << "\" y=\"" << plot_bottom + 16 << "\" text-anchor=\"middle\">"
          << Number(t) << "</text>";
    }
  }
  svg << "<rect x=\"" << f.left << "\" y=\"" << f.top << "\" width=\"" << plot_right - f.left << "\" height=\""
      << plot_bottom - f.top << "\" fill=\"none\" stroke=\"#444\"/>"
      << "<text x=\"" << (f.left + plot_right) / 2 << "\" y=\"" << f.height - 6 << "\" text-anchor=\"middle\">"
      << Escape(o.x_label) << "</text>"
      << "<text transform=\"translate(14," << (f.top + plot_bottom) / 2 << ") rotate(-90)\" text-anchor=\"middle\">"
      << Escape(o.y_label) << (f.log_y ? " (log)" : "") << "</text>";
  return svg.str();
}

std::string Legend(const Frame& f, const std::vector<Series>& series) {
  std::ostringstream svg;
  for (std::size_t k = 0; k < series.size(); ++k) {
    const double y = f.top + 8 + 16.0 * static_cast<double>(k);
    svg << "<rect x=\"" << f.width - f.right + 10 << "\" y=\"" << y - 8 << "\" width=\"12\" height=\"10\" fill=\""
        << kPalette[k % 8] << "\"/><text x=\"" << f.width - f.right + 26 << "\" y=\"" << y + 1 << "\">"
        << Escape(series[k].name) << "</text>";
  }
  return svg.str();
}

// A bar chart's category label centred at x under its group, kept within the group's width so
// neighbouring labels never run into each other: words wrap onto up to three lines, and a word
// too long for the width is set smaller. Widths are estimated at 0.62 em per character (wider
// than sans-serif's average, so the estimate errs towards wrapping).
std::string CategoryLabel(const std::string& label, double x, double y, double width) {
  constexpr double kEm = 0.62;
  const double room = 0.9 * width;
  double size = 11;
  std::vector<std::string> words;
  {
    std::istringstream in(label);
    for (std::string w; in >> w;) words.push_back(w);
  }
  if (words.empty()) return "";
  std::size_t longest = 0;
  for (const auto& w : words) longest = std::max(longest, w.size());
  size = std::clamp(room / (kEm * static_cast<double>(longest)), 6.0, 11.0);
  const std::size_t per_line = std::max<std::size_t>(1, static_cast<std::size_t>(room / (kEm * size)));
  std::vector<std::string> lines;
  for (const auto& w : words) {
    if (!lines.empty() && lines.back().size() + 1 + w.size() <= per_line) {
      lines.back() += " " + w;
    } else {
      lines.push_back(w);
    }
  }
  if (lines.size() > 3) {  // the rest on the last line, smaller
    for (std::size_t k = 3; k < lines.size(); ++k) lines[2] += " " + lines[k];
    lines.resize(3);
    size = std::max(6.0, std::min(size, room / (kEm * static_cast<double>(lines[2].size()))));
  }
  std::ostringstream svg;
  svg << "<text class=\"category\" x=\"" << x << "\" y=\"" << y << "\" text-anchor=\"middle\" font-size=\"" << Number(size)
      << "\">";
  for (std::size_t k = 0; k < lines.size(); ++k) {
    svg << "<tspan x=\"" << x << "\"" << (k ? " dy=\"" + Number(size * 1.1) + "\"" : std::string()) << ">" << Escape(lines[k])
        << "</tspan>";
  }
  svg << "<title>" << Escape(label) << "</title></text>";
  return svg.str();
}

}  // namespace

std::string Escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out.push_back(c);
    }
  }
  return out;
}

std::string DataUri(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  CCGS_CHECK(in, file.string() << ": cannot be read for the report");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string ext = file.extension().string();
  const std::string type = ext == ".png" ? "image/png" : ext == ".svg" ? "image/svg+xml" : "image/jpeg";
  return "data:" + type + ";base64," + Base64(bytes);
}

std::vector<double> NiceTicks(double lo, double hi, int count) {
  if (!(hi > lo)) return {lo};
  const double raw = (hi - lo) / std::max(count, 1);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (const double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * magnitude;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + 1e-9 * step; t += step) ticks.push_back(std::fabs(t) < 1e-12 * step ? 0 : t);
  return ticks;
}

std::string SvgLinePlot(const std::vector<Series>& series, const PlotOptions& o) {
  Frame f;
  f.log_y = o.log_y;
  f.width = o.width;
  f.height = o.height;
  bool any = false;
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& s : series) {
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.y[i]) || (o.log_y && s.y[i] <= 0)) continue;
      const double v = o.log_y ? std::log10(s.y[i]) : s.y[i];
      x0 = std::min(x0, s.x[i]), x1 = std::max(x1, s.x[i]), y0 = std::min(y0, v), y1 = std::max(y1, v);
      any = true;
    }
  }
  if (any) {
    if (x1 <= x0) x1 = x0 + 1;
    if (y1 <= y0) y0 -= 0.5, y1 += 0.5;
    const double pad = 0.05 * (y1 - y0);
    f.x0 = x0, f.x1 = x1, f.y0 = o.log_y ? y0 - pad : std::min(0.0, y0 - pad), f.y1 = y1 + pad;
  }
  std::ostringstream svg;
  svg << Axes(f, o, true);
  for (std::size_t k = 0; k < series.size(); ++k) {
    svg << "<polyline fill=\"none\" stroke-width=\"1.6\" stroke=\"" << kPalette[k % 8] << "\" points=\"";
    for (std::size_t i = 0; i < series[k].x.size() && i < series[k].y.size(); ++i) {
      const double y = series[k].y[i];
      if (!std::isfinite(y) || (o.log_y && y <= 0)) continue;
      svg << f.X(series[k].x[i]) << "," << f.Y(y) << " ";
    }
    svg << "\"/>";
  }
  if (!any) svg << "<text x=\"" << o.width / 2 << "\" y=\"" << o.height / 2 << "\" text-anchor=\"middle\">no data</text>";
  svg << Legend(f, series) << "</svg>";
  return svg.str();
}

std::string SvgBarChart(const std::vector<std::string>& categories, const std::vector<Series>& series,
                        const PlotOptions& o) {
  Frame f;
  f.width = o.width;
  f.height = o.height;
  double hi = 0;
  for (const auto& s : series) for (const double v : s.y) if (std::isfinite(v)) hi = std::max(hi, v);
  f.y1 = hi > 0 ? hi * 1.1 : 1;
  std::ostringstream svg;
  svg << Axes(f, o, false);
  const double plot_w = f.width - f.left - f.right;
  const double group_w = plot_w / std::max<std::size_t>(categories.size(), 1);
  const double bar_w = 0.8 * group_w / std::max<std::size_t>(series.size(), 1);
  for (std::size_t g = 0; g < categories.size(); ++g) {
    const double gx = f.left + g * group_w;
    for (std::size_t k = 0; k < series.size(); ++k) {
      if (g >= series[k].y.size() || !std::isfinite(series[k].y[g])) continue;
      const double v = series[k].y[g], x = gx + 0.1 * group_w + k * bar_w;
      svg << "<rect x=\"" << x << "\" y=\"" << f.Y(v) << "\" width=\"" << bar_w * 0.92 << "\" height=\""
          << f.Y(0) - f.Y(v) << "\" fill=\"" << kPalette[k % 8] << "\"><title>" << Escape(categories[g]) << ", "
          << Escape(series[k].name) << ": " << Number(v) << "</title></rect>"
          << "<text x=\"" << x + bar_w * 0.46 << "\" y=\"" << f.Y(v) - 3 << "\" text-anchor=\"middle\" font-size=\"9\">"
          << Number(v) << "</text>";
    }
    svg << CategoryLabel(categories[g], gx + group_w / 2, f.height - f.bottom + 14, group_w);
  }
  svg << Legend(f, series) << "</svg>";
  return svg.str();
}

}  // namespace ccgs::report
