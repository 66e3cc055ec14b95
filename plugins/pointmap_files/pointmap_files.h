// Pointmaps read from per-frame NumPy files, the form DUSt3R / MASt3R global alignment produces.
//
// Format (one pair of files per frame, in one folder):
//   <dir>/<frame name>.npy       float32 (or float64) array of shape (H, W, 3): world x, y, z per
//                                pixel, row-major, in the sequence's world frame (the frame of the
//                                dataset's camera poses when the pointmaps are to be used beyond
//                                association); NaN/inf mark pixels without a point.
//   <dir>/<frame name>_conf.npy  optional, shape (H, W): confidence per pixel (> 0 = usable).
// When no file is named after the frame, <dir>/<frame index>.npy (and <index>_conf.npy) is tried.
// A pointmap at another resolution than the frame is resized with nearest neighbour (warning).
// scripts/export_dust3r_pointmaps.py writes this layout from a DUSt3R scene.
#pragma once

#include <filesystem>

#include "ccgs/sdk/types.h"

namespace ccgs::pointmap_files {

struct PointmapFilesOptions {
  std::filesystem::path dir;
  double min_confidence = 0;  // confidences at or below become 0
};

// Throws ccgs::InputError naming the file when it is missing or has the wrong shape or dtype.
sdk::Pointmap ReadFramePointmap(const sdk::Frame& frame, const PointmapFilesOptions& options);

}  // namespace ccgs::pointmap_files
