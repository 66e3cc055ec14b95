// The body of `ccgs run` (and `ccgs demo`): open the config's dataset, run its stages through the
// plugins, write the outputs, export the field when the config asks, and summarise.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "framework/cli/command.h"
#include "framework/io/dataset.h"
#include "framework/pipeline/runner.h"
#include "framework/pipeline/scene_config.h"

namespace ccgs::cli {

struct RunReport {
  std::unique_ptr<io::Dataset> dataset;
  std::vector<sdk::Frame> frames;           // the training frames the stages ran on
  pipeline::PipelineResult result;
  std::vector<pipeline::StageRecord> steps; // load, the stages, write, export
  std::vector<std::string> files;           // written, relative to the output folder
  bool stopped_early = false;
};

RunReport RunPipeline(const pipeline::SceneConfig& config, const GlobalOptions& global);

// Ends a run: writes summary.json into the output folder and prints the summary (JSON, or the
// table followed by a note when the run stopped early).
void FinishRun(const pipeline::SceneConfig& config, const RunReport& report, double total_seconds, bool json);

}  // namespace ccgs::cli
