#include "plugins/optimizer_ccgs/memory_estimate.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace ccgs::optim {
namespace {

std::string GiB(std::uint64_t bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f GiB", static_cast<double>(bytes) / (1024.0 * 1024.0 * 1024.0));
  return text;
}

}  // namespace

std::int64_t InitialGaussianCount(const OptimizerOptions& options, const sdk::OptimizationInput& input) {
  std::int64_t count = input.cloud ? static_cast<std::int64_t>(input.cloud->size()) : 0;
  if (count == 0) {
    for (const auto& frame : input.frames) {
      for (const float z : frame.depth.pixels) count += z > 0 ? 1 : 0;
    }
  }
  return std::min(count, options.max_initial_gaussians);
}

MemoryEstimate EstimateMemory(const OptimizerOptions& options, std::int64_t initial_gaussians,
                              std::span<const sdk::Frame> frames) {
  MemoryEstimate e;
  e.initial_gaussians = initial_gaussians;
  const std::uint64_t sh = static_cast<std::uint64_t>((options.sh_degree + 1) * (options.sh_degree + 1)) * 3;
  // The trained values of one Gaussian: mean 3, log-scale 3, rotation 4, opacity 1, SH, identity.
  const std::uint64_t parameters = 11 + sh + static_cast<std::uint64_t>(options.identity_dim);
  // Each parameter has its value, its gradient and two Adam moments; the render keeps about 24
  // floats of projected state and each Gaussian lands in a few tiles (key and value, twice for
  // the sort's buffers), and densification keeps its statistics.
  e.bytes_per_gaussian = 4 * (4 * parameters + 24 + 8) + 4 * 16;
  e.gaussian_bytes = static_cast<std::uint64_t>(std::max<std::int64_t>(0, initial_gaussians)) * e.bytes_per_gaussian;
  for (const auto& frame : frames) {
    // RGB as floats, the mask classes, the depth.
    const std::uint64_t pixels = static_cast<std::uint64_t>(frame.rgb.width) * static_cast<std::uint64_t>(frame.rgb.height);
    e.frame_bytes += pixels * (12 + 4 + 4);
  }
  e.total_bytes = e.gaussian_bytes + e.frame_bytes;
  return e;
}

std::uint64_t AvailableMemoryBytes() {
  std::ifstream meminfo("/proc/meminfo");
  std::string line;
  while (std::getline(meminfo, line)) {
    if (line.rfind("MemAvailable:", 0) == 0) {
      std::istringstream in(line.substr(13));
      std::uint64_t kib = 0;
      if (in >> kib) return kib * 1024;
    }
  }
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page) : 0;
}

std::string CheckMemory(const MemoryEstimate& e, std::uint64_t available, const OptimizerOptions& options) {
  if (available == 0 || e.total_bytes <= available) return "";
  std::ostringstream m;
  m << "optimiser: the field would need about " << GiB(e.total_bytes) << " at the start of training ("
    << e.initial_gaussians << " initial Gaussians x " << e.bytes_per_gaussian << " bytes, plus " << GiB(e.frame_bytes)
    << " of training views), more than the " << GiB(available) << " this machine has available; lower the optimizer "
    << "option 'max_initial_gaussians' (now " << options.max_initial_gaussians << "), e.g. to "
    << std::max<std::int64_t>(1000, static_cast<std::int64_t>((available / 2 - std::min(available / 2, e.frame_bytes)) /
                                                               e.bytes_per_gaussian))
    << ", or use fewer frames (dataset.stride, dataset.max_frames)";
  return m.str();
}

}  // namespace ccgs::optim
