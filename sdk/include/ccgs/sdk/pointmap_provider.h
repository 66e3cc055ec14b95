// Stage 2: per-frame pointmaps in one world frame for a whole sequence.
#pragma once

#include "ccgs/sdk/cxx20.h"  // first: it stops a pre-C++20 build with a plain message

#include <span>
#include <vector>

#include "ccgs/sdk/status.h"
#include "ccgs/sdk/types.h"

namespace ccgs::sdk {

class PointmapProvider {
 public:
  virtual ~PointmapProvider() = default;
  // Fills `out` with one pointmap per frame, in order, at each frame's RGB resolution.
  virtual Status Compute(std::span<const Frame> frames, const ProgressCallback& progress,
                         std::vector<Pointmap>* out) = 0;
};

}  // namespace ccgs::sdk
