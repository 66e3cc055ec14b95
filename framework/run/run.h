// A run as one transaction, the call `ccgs run`, `ccgs demo` and host applications share: open
// the config's dataset, run its stages through plugins from a host, write the outputs (masks,
// segmented cloud, field), export what the config's `export:` section asks, then write
// summary.json and report.html and replace the output folder in one step (core::StagedOutput:
// staging folder, lock, atomic swap). A signal (inside a core::InterruptScope) stops the running
// stage; nothing is committed and the previous output stays.
//
// Host applications:
//   plugin::PluginHost host;
//   host.ScanFolders(plugin::DefaultSearchPath());
//   pipeline::SceneConfig config = pipeline::LoadSceneConfig("scene.yaml");  // or built in code
//   const run::RunSummary summary = run::RunScene(config, host, my_progress_callback);
#pragma once

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ccgs/sdk/sdk.h"
#include "framework/core/output_paths.h"
#include "framework/core/staged_output.h"
#include "framework/io/dataset.h"
#include "framework/pipeline/runner.h"
#include "framework/pipeline/scene_config.h"
#include "framework/plugin/plugin_host.h"

namespace ccgs::run {

struct RunOptions {
  // On SIGINT/SIGTERM keep what was done in OUTPUT.partial (the previous output stays either way).
  bool keep_partial = false;
  // Write the result folder. Off (ablation rows), the run stages nothing and takes no lock: the
  // result is only in memory (RunState::result), for the caller to score.
  bool write_outputs = true;
  // report.html's title; empty: "ccgs report — <output folder name>".
  std::string report_title;
  // "optimise": take the optimiser's input from the previous output's stage folder (OUTPUT/stages,
  // docs/STAGES.md) when its fingerprint matches the config, instead of segmenting, computing
  // pointmaps and associating again (a mismatch is refused, naming what changed); "" or
  // "segment": every stage runs.
  std::string from;
  // Stop after this stage: "segment", "pointmap", "associate" (masks, P^s and OUTPUT/stages, no
  // field) or "optimise"; "" = after the last configured stage.
  std::string until;
};

// A run between StartRun and FinishRun: the dataset, what the stages produced and the staged folder.
struct RunState {
  std::unique_ptr<io::Dataset> dataset;
  std::vector<sdk::Frame> frames;             // the training frames the stages ran on
  pipeline::PipelineResult result;
  std::vector<pipeline::StageRecord> steps;   // load, the stages, write, export, and what a caller adds
  std::vector<std::string> files;             // written, relative to the output folder
  bool stopped_early = false;
  std::unique_ptr<core::StagedOutput> output; // where the outputs are being written, until FinishRun

  // The staging folder, where a caller may add files (renders, evaluations) before FinishRun.
  const std::filesystem::path& staging() const;
};

struct RunSummary {
  nlohmann::json json;                        // summary.json's content
  std::vector<pipeline::StageRecord> steps;
  std::filesystem::path output;               // the committed result folder
  double total_seconds = 0;
};

// Everything a run reads that exists on disk: the dataset, the config, the instance ground truth
// and every stage option naming an existing file or folder (mask and pointmap folders). The run's
// output may be none of them, hold none and lie inside none (core::CheckOutputApart, which
// StartRun calls before any work).
std::vector<core::InputPath> RunInputs(const pipeline::SceneConfig& config);

// Checks everything that can be checked before the expensive stages (export formats, that the
// output can be written and is not locked by another run, the frame files, every plugin's
// options), then loads the training frames, runs the stages with `progress` (which may return
// false to stop the current stage early), writes the outputs and exports. Throws
// core::Interrupted when a signal arrived (unless options.keep_partial).
RunState StartRun(const pipeline::SceneConfig& config, const plugin::PluginHost& host,
                  const sdk::ProgressCallback& progress, const RunOptions& options = {});

// Ends a run: writes summary.json and report.html into the staging folder and commits it as the
// config's output folder. Throws core::Interrupted when a signal arrived (the previous output
// stays; with keep_partial the staged result moves to OUTPUT.partial).
RunSummary FinishRun(const pipeline::SceneConfig& config, RunState& state, double total_seconds,
                     const RunOptions& options = {});

// StartRun + FinishRun: the same result folder as `ccgs run` on the config. Its errors name files
// by the output folder as configured (core::StagedOutput::InUserTerms), never the staging folder.
RunSummary RunScene(const pipeline::SceneConfig& config, const plugin::PluginHost& host,
                    const sdk::ProgressCallback& progress, const RunOptions& options = {});

}  // namespace ccgs::run
