// Precomputed masks read from files, the way users feed SAM today. For a frame named N, the first
// of these that exists is used:
//   <dir>/N/metadata.csv + <dir>/N/<id>.png  SAM's automatic mask generator output (amg.py): one
//                                            binary PNG per mask, metadata.csv with a header row
//                                            whose first column is the mask id (area and
//                                            predicted_iou columns are used when present);
//                                            overlapping masks are resolved smaller-on-top.
//   <dir>/N.png                              a single-channel id PNG (Gaussian Grouping's
//                                            object_mask/): pixel value = mask id, 0 = none.
//   <dir>/<frame index>.png or <dir>/<frame index>/  the same, named by index.
// Masks at another resolution than the frame are resized with nearest neighbour and a warning.
#pragma once

#include <filesystem>

#include "ccgs/sdk/types.h"

namespace ccgs::segmenter_maskfiles {

// Throws ccgs::InputError naming the file or folder at fault.
sdk::MaskSet ReadFrameMasks(const sdk::Frame& frame, const std::filesystem::path& dir);

}  // namespace ccgs::segmenter_maskfiles
