// Writes what a pipeline run produced into its output folder, each file atomically:
//   masks/<frame>.png           consistent object ids (16-bit PNG, 0 = no object)
//   masks/preview/<frame>.png   the same ids in colour, for people
//   segmented_cloud.ply         P^s: xyz, rgb and int label
//   field.ply (+ field.field.json)  the Gaussian segmentation field (3DGS PLY + label + identity)
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "framework/pipeline/runner.h"

namespace ccgs::run {

// Returns the files written (relative to `output_dir`). Creates the folder; throws naming the
// folder when it cannot be written.
std::vector<std::string> WriteRunOutputs(const pipeline::PipelineResult& result, std::span<const sdk::Frame> frames,
                                         const std::filesystem::path& output_dir);

}  // namespace ccgs::run
