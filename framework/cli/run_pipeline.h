// `ccgs run` and `ccgs demo` around the run library (framework/run/run.h): the plugins from the
// tool's search path, progress on the terminal, the closing summary printed.
#pragma once

#include "framework/cli/command.h"
#include "framework/core/progress.h"
#include "framework/pipeline/scene_config.h"
#include "framework/run/run.h"

namespace ccgs::cli {

using RunReport = run::RunState;
using run::RunOptions;

// The tool's progress on the terminal (silent with --quiet): a signal (Ctrl-C, inside a
// core::InterruptScope) asks the running step to stop.
class ToolProgress {
 public:
  explicit ToolProgress(const GlobalOptions& global);
  // Bound to this object, which must outlive it.
  sdk::ProgressCallback Callback();
  // Ends the current step's line.
  void Finish() { reporter_.Finish(); }

 private:
  core::ProgressReporter reporter_;
};

// run::StartRun with the tool's plugins and progress reporter. Call it inside a
// core::InterruptScope.
RunReport RunPipeline(const pipeline::SceneConfig& config, const GlobalOptions& global, const RunOptions& options = {});

// run::FinishRun, then prints the summary (JSON, or the table).
void FinishRun(const pipeline::SceneConfig& config, RunReport& report, double total_seconds, bool json,
               const RunOptions& options = {});

// Prints a run's summary: JSON, or the table.
void PrintSummary(const run::RunSummary& summary, bool json);

// The --keep-partial flag that `ccgs run` and `ccgs demo` share.
void AddRunOptions(CLI::App& command, RunOptions& options);

}  // namespace ccgs::cli
