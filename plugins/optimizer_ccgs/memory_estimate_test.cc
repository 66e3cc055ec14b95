// The optimiser's memory estimate: the figures it is made of, and the refusal's text.
#include "plugins/optimizer_ccgs/memory_estimate.h"

#include <gtest/gtest.h>

#include <vector>

namespace ccgs::optim {
namespace {

TEST(MemoryEstimate, CountsGaussiansAndFramesAndRefusesWhatCannotFit) {
  OptimizerOptions options;  // SH degree 3, identity_dim 16: 11 + 48 + 16 = 75 parameters
  std::vector<sdk::Frame> frames(105);
  for (auto& f : frames) {
    f.rgb = sdk::ImageRgb8(320, 240, 3);
    f.depth = sdk::DepthImage(320, 240, 1);
    std::fill(f.depth.pixels.begin(), f.depth.pixels.end(), 1.0f);
  }
  // Without a cloud the depth points stand in, capped by max_initial_gaussians.
  sdk::SegmentedPointCloud none;
  const sdk::OptimizationInput input{frames, {}, &none};
  EXPECT_EQ(InitialGaussianCount(options, input), 50000);
  options.max_initial_gaussians = std::int64_t{1} << 40;  // the paper preset: unlimited
  EXPECT_EQ(InitialGaussianCount(options, input), 105 * 320 * 240);
  const MemoryEstimate e = EstimateMemory(options, 8064000, frames);
  EXPECT_EQ(e.bytes_per_gaussian, 4u * (4 * 75 + 32) + 64);
  EXPECT_EQ(e.gaussian_bytes, 8064000ull * e.bytes_per_gaussian);
  EXPECT_EQ(e.frame_bytes, 105ull * 320 * 240 * 20);
  EXPECT_EQ(e.total_bytes, e.gaussian_bytes + e.frame_bytes);
  // 8M Gaussians need about 10.5 GiB: refused on a machine with 8 GiB, accepted with 24.
  const std::uint64_t gib = std::uint64_t{1} << 30;
  EXPECT_EQ(CheckMemory(e, 24 * gib, options), "");
  EXPECT_EQ(CheckMemory(e, 0, options), "");  // unknown: no check
  const std::string refusal = CheckMemory(e, 8 * gib, options);
  EXPECT_EQ(refusal.rfind("optimiser: the field would need about 10.6 GiB at the start of training (8064000 initial "
                          "Gaussians x 1392 bytes, plus 0.2 GiB of training views), more than the 8.0 GiB this "
                          "machine has available; lower the optimizer option 'max_initial_gaussians' (now "
                          "1099511627776), e.g. to ",
                          0),
            0u)
      << refusal;
  EXPECT_GT(AvailableMemoryBytes(), 0u);
}

}  // namespace
}  // namespace ccgs::optim
