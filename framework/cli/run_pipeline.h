// The body of `ccgs run` (and `ccgs demo`): open the config's dataset, run its stages through the
// plugins, write the outputs, export the field when the config asks, and summarise. The output
// folder is one transaction (core::StagedOutput): everything is written into a staging folder
// and replaces the previous output only when FinishRun commits it.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "framework/cli/command.h"
#include "framework/core/staged_output.h"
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
  std::unique_ptr<core::StagedOutput> output;  // where the outputs are being written, until FinishRun
};

struct RunOptions {
  // On SIGINT/SIGTERM, keep what was done in OUTPUT.partial (the previous output stays untouched
  // either way).
  bool keep_partial = false;
};

// Checks everything that can be checked before the expensive stages (export formats, that the
// output can be written and is not locked by another run, the frame files, every plugin's
// options), then runs. Call it inside a core::InterruptScope: a signal stops the current stage
// and throws core::Interrupted (after staging the partial result when options.keep_partial).
RunReport RunPipeline(const pipeline::SceneConfig& config, const GlobalOptions& global, const RunOptions& options = {});

// Ends a run: writes summary.json, replaces the output folder with what was staged and prints the
// summary (JSON, or the table). Throws core::Interrupted when a signal arrived (the previous
// output stays; with keep_partial the staged result moves to OUTPUT.partial).
void FinishRun(const pipeline::SceneConfig& config, RunReport& report, double total_seconds, bool json,
               const RunOptions& options = {});

// The --keep-partial flag that `ccgs run` and `ccgs demo` share.
void AddRunOptions(CLI::App& command, RunOptions& options);

}  // namespace ccgs::cli
