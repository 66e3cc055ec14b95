// A weight-free segmenter for RGB-D frames: graph-based segmentation (Felzenszwalb-Huttenlocher)
// on the 8-connected pixel grid, with edge weights that combine colour difference, relative depth
// jumps and the angle between surface normals, followed by merging of regions smaller than a
// minimum size into their most similar neighbour. Frames without depth are segmented on colour.
#pragma once

#include "ccgs/sdk/options.h"
#include "ccgs/sdk/types.h"

namespace ccgs::segmenter_rgbd {

struct RgbdSegmentationOptions {
  double k = 20;                // merge threshold scale k / |C| at 320x240 (scaled with the pixel
                                // count): larger gives larger regions
  double colour_weight = 1.0;   // weight of the RGB distance (0..255 scaled to 0..1)
  double depth_scale = 1.0;     // a depth jump of this fraction of the depth weighs 1
  double normal_weight = 2.0;   // weight of 1 - cos(angle between normals)
  double min_region = 0.002;    // regions smaller than this fraction of the image are merged away
  double blur = 0.8;            // Gaussian sigma (pixels) applied to colour before segmenting
  void Check() const;           // the schema's ranges; throws std::invalid_argument naming the field
};

// The segmenter_rgbd plugin's option table.
const sdk::OptionSchema<RgbdSegmentationOptions>& RgbdSegmentationSchema();

// Labels 1..K per pixel at the RGB resolution (0 only where the image is empty).
sdk::LabelImage SegmentRgbd(const sdk::Frame& frame, const RgbdSegmentationOptions& options);

}  // namespace ccgs::segmenter_rgbd
