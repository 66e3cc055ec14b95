// Stage 3: turns per-frame masks with arbitrary ids into globally consistent object ids and the
// segmented point cloud P^s.
#pragma once

#include "ccgs/sdk/cxx20.h"  // first: it stops a pre-C++20 build with a plain message

#include <span>
#include <vector>

#include "ccgs/sdk/status.h"
#include "ccgs/sdk/types.h"

namespace ccgs::sdk {

struct AssociationInput {
  std::span<const Frame> frames;
  std::span<const MaskSet> masks;        // one per frame, same order
  std::span<const Pointmap> pointmaps;   // one per frame, same order; may be empty for 2D associators
};

struct AssociationResult {
  std::vector<MaskSet> masks;     // one per frame, ids consistent across the sequence
  SegmentedPointCloud cloud;      // P^s (may be empty for associators that work in 2D only)
  StageSummary summary;
};

class Associator {
 public:
  virtual ~Associator() = default;
  virtual Status Associate(const AssociationInput& input, const ProgressCallback& progress,
                           AssociationResult* out) = 0;
};

}  // namespace ccgs::sdk
