// ScanNet's 3D instance ground truth, built as ScanNet's own tools build it: the scan's mesh
// (<scan>_vh_clean_2.ply) gives the points, its over-segmentation (<scan>_vh_clean_2.0.010000.segs.json,
// "segIndices": one segment id per vertex) groups them, and the annotation (<scan>.aggregation.json,
// "segGroups": objectId and the segments of each annotated object) names the instances. A vertex
// gets label objectId + 1 (0 = not annotated; a segment listed by two groups goes to the later,
// as ScanNet's export script does). The scan's _vh_clean_2.labels.ply holds semantic classes
// only, which is why it is not used as instance ground truth.
#pragma once

#include <filesystem>

#include "ccgs/sdk/types.h"

namespace ccgs::io {

// The three files of one scan.
struct ScanNetInstanceFiles {
  std::filesystem::path mesh, segments, aggregation;
};

// Finds <scan>_vh_clean_2.ply, <scan>_vh_clean_2.0.010000.segs.json and <scan>.aggregation.json in
// `dir` (one scan); false when any is missing.
bool FindScanNetInstanceFiles(const std::filesystem::path& dir, ScanNetInstanceFiles* files);

// The mesh's vertices with their colours and instance labels. Throws ccgs::InputError naming the
// file at fault: unreadable JSON, missing keys, a segment count that is not the vertex count, a
// group naming a segment no vertex has.
sdk::SegmentedPointCloud ReadScanNetInstances(const ScanNetInstanceFiles& files);

}  // namespace ccgs::io
