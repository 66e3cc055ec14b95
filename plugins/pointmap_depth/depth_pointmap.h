// Back-projection of a depth image into world points at the colour image's resolution: the body of
// the pointmap_depth plugin, shared with the benchmarks. Depth may have its own resolution and
// intrinsics (frame.depth_camera, same pose); each colour pixel takes the depth sample its ray hits
// (nearest neighbour). Missing depth gives confidence 0.
#pragma once

#include "ccgs/sdk/options.h"
#include "ccgs/sdk/types.h"

namespace ccgs::pointmap_depth {

struct DepthPointmapOptions {
  double min_depth = 0.05;  // metres; readings at or below are treated as missing
  double max_depth = 0;     // metres; readings beyond are missing; 0 = no limit
  void Check() const;  // the schema's ranges and max_depth > min_depth; throws std::invalid_argument
};

// The pointmap_depth plugin's option table.
const sdk::OptionSchema<DepthPointmapOptions>& DepthPointmapSchema();

// Throws ccgs::InputError naming the frame when it has no depth or its camera is unusable.
sdk::Pointmap DepthToPointmap(const sdk::Frame& frame, const DepthPointmapOptions& options);

}  // namespace ccgs::pointmap_depth
