// A benchmark tool, not a segmenter: turns ground-truth instance images into SAM-like
// *inconsistent* masks (fresh random ids per frame, boundary erosion/dilation, merges of touching
// masks, splits, nested part masks carved out of wholes, dropped and small masks), so the
// benchmarks can measure association under realistic segmenter noise. Deterministic per
// (seed, frame).
#pragma once

#include <cstdint>

#include "ccgs/sdk/options.h"
#include "ccgs/sdk/types.h"

namespace ccgs::segmenter_noisy_gt {

struct MaskNoiseOptions {
  std::uint64_t seed = 1;
  double split_rate = 0.15;  // chance a mask is cut in two by a random line through its centroid
  double part_rate = 0.15;   // chance a part mask (a blob around an inner pixel) is carved out of it
  double merge_rate = 0.15;  // chance, per pair of touching masks, that they come as one mask
  double drop_rate = 0.05;   // chance a mask is missing
  int boundary_px = 2;       // each mask is eroded or dilated by 0..boundary_px pixels
  int min_area = 64;         // masks smaller than this many pixels are dropped (as SAM drops specks)
  void Check() const;        // the schema's ranges; throws std::invalid_argument naming the field
};

// The noise options' table (the segmenter_noisy_gt plugin extends it with its folder).
const sdk::OptionSchema<MaskNoiseOptions>& MaskNoiseSchema();

// Noisy masks for one frame; `frame` salts the seed so every frame draws its own noise.
sdk::LabelImage MakeNoisyMasks(const sdk::LabelImage& ground_truth, const MaskNoiseOptions& options,
                               sdk::frame_t frame);

}  // namespace ccgs::segmenter_noisy_gt
