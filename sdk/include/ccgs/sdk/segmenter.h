// Stage 1: per-frame instance segmentation. Ids need not be consistent between frames.
#pragma once

#include "ccgs/sdk/cxx20.h"  // first: it stops a pre-C++20 build with a plain message

#include "ccgs/sdk/status.h"
#include "ccgs/sdk/types.h"

namespace ccgs::sdk {

class Segmenter {
 public:
  virtual ~Segmenter() = default;
  // Fills `out` with the frame's masks: labels at the frame's RGB resolution, out->frame = frame.index.
  virtual Status Segment(const Frame& frame, MaskSet* out) = 0;
};

}  // namespace ccgs::sdk
