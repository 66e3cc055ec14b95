// What the optimiser will hold in memory, estimated before it allocates anything, so a preset that
// cannot fit (the paper preset's unlimited initial count on 8M depth points, say) is refused with
// the figures instead of ending in the kernel's OOM killer.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "ccgs/sdk/gaussian_optimizer.h"
#include "ccgs/sdk/types.h"
#include "plugins/optimizer_ccgs/optimizer_options.h"

namespace ccgs::optim {

struct MemoryEstimate {
  std::int64_t initial_gaussians = 0;  // after the max_initial_gaussians subsampling
  std::uint64_t bytes_per_gaussian = 0;  // parameters, Adam moments, gradients, render state, tile lists
  std::uint64_t gaussian_bytes = 0;
  std::uint64_t frame_bytes = 0;       // the training views held for the whole run
  std::uint64_t total_bytes = 0;
};

// The count the optimiser starts from: the segmented cloud's size, or (without a cloud) the
// frames' valid depth pixels, capped by max_initial_gaussians.
std::int64_t InitialGaussianCount(const OptimizerOptions& options, const sdk::OptimizationInput& input);

// The estimate at the start of training (the peak is larger still once densification grows the
// field, so a start that does not fit is certain to fail).
MemoryEstimate EstimateMemory(const OptimizerOptions& options, std::int64_t initial_gaussians,
                              std::span<const sdk::Frame> frames);

// The memory this machine can give the process: MemAvailable of /proc/meminfo, or the physical
// memory; 0 when unknown (no check is made then).
std::uint64_t AvailableMemoryBytes();

// "" when the estimate fits in `available` bytes (or available is 0), else the message refusing
// it: the estimate, the machine's memory and the option that lowers it.
std::string CheckMemory(const MemoryEstimate& estimate, std::uint64_t available, const OptimizerOptions& options);

}  // namespace ccgs::optim
