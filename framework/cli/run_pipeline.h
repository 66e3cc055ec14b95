// The body of `ccgs run` (and `ccgs demo`): open the config's dataset, run its stages through the
// plugins, write the outputs and a summary (summary.json in the output folder).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>

#include "framework/cli/command.h"
#include "framework/pipeline/scene_config.h"

namespace ccgs::cli {

struct RunReport {
  nlohmann::json summary;  // what summary.json holds
  std::string table;       // the human summary
  bool stopped_early = false;
};

RunReport RunPipeline(const pipeline::SceneConfig& config, const GlobalOptions& global);

}  // namespace ccgs::cli
