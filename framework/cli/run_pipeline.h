// `ccgs run` and `ccgs demo` around the run library (framework/run/run.h): the plugins from the
// tool's search path, progress on the terminal, the closing summary printed.
#pragma once

#include "framework/cli/command.h"
#include "framework/pipeline/scene_config.h"
#include "framework/run/run.h"

namespace ccgs::cli {

using RunReport = run::RunState;
using run::RunOptions;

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
