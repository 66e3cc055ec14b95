// One frame prepared for association: masks as dense local indices, the regular grid of sampled
// pixels that have a valid 3D point, mask sizes and which masks touch. Input checks live here.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "ccgs/sdk/types.h"

namespace ccgs::plugins {

struct FrameSamples {
  int width = 0, height = 0;
  int stride = 1;
  int grid_width = 0, grid_height = 0;  // sampling grid: cell (gx, gy) is pixel (gx * stride, gy * stride)
  std::vector<int> local;               // [H * W] local mask index, -1 = no mask
  std::vector<sdk::label_t> ids;        // input id of each local mask
  std::vector<int> samples;             // grid cells whose pixel has a valid point
  std::vector<int> sample_pixel;        // pixel index of each sample
  std::vector<int> sample_mask;         // local mask of each sample, -1 = none
  std::vector<int> mask_size;           // valid samples per local mask
  std::vector<std::pair<int, int>> touching;  // local mask pairs adjacent on the grid (a < b)
  std::int64_t non_finite = 0;          // points ignored because a coordinate was NaN or infinite
  bool no_masks = false;                // the frame's mask set was empty
  std::size_t cell_count() const { return static_cast<std::size_t>(grid_width) * grid_height; }
};

// Checks sizes and ids (throws ccgs::InputError naming the frame) and samples the frame. A
// pointmap with an empty confidence counts every finite point as valid.
FrameSamples SampleFrame(const sdk::Frame& frame, const sdk::MaskSet& masks, const sdk::Pointmap& pointmap,
                         int stride, double min_confidence);

// Median distance between the points of horizontally neighbouring samples (0 when none).
double MedianSampleSpacing(const FrameSamples& samples, const sdk::Pointmap& pointmap);

// Frame size for checks: the camera's, else the RGB image's.
std::pair<int, int> FrameSize(const sdk::Frame& frame);

}  // namespace ccgs::plugins
