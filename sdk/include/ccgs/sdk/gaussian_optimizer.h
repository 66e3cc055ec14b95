// Stage 4: fits a Gaussian segmentation field to the frames, consistent masks and P^s.
#pragma once

#include "ccgs/sdk/cxx20.h"  // first: it stops a pre-C++20 build with a plain message

#include <span>

#include "ccgs/sdk/status.h"
#include "ccgs/sdk/types.h"

namespace ccgs::sdk {

struct OptimizationInput {
  std::span<const Frame> frames;          // training views
  std::span<const MaskSet> masks;         // consistent masks, one per training view
  const SegmentedPointCloud* cloud = nullptr;  // initialisation and 3D supervision
};

class GaussianOptimizer {
 public:
  virtual ~GaussianOptimizer() = default;
  // Runs the optimisation, calling `progress` as it goes (returning false stops early with the field
  // as it is). Fills `field` and `summary` (iterations, time, final losses, Gaussian count …).
  virtual Status Optimize(const OptimizationInput& input, const ProgressCallback& progress,
                          GaussianField* field, StageSummary* summary) = 0;
};

}  // namespace ccgs::sdk
