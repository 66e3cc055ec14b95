#include "framework/cli/run_pipeline.h"

#include <cstdio>

#include "framework/cli/plugin_loading.h"
#include "framework/core/interrupt.h"

namespace ccgs::cli {

ToolProgress::ToolProgress(const GlobalOptions& global)
    : reporter_(global.quiet ? core::ProgressReporter::Style::kSilent : core::ProgressReporter::Style::kAuto) {}

sdk::ProgressCallback ToolProgress::Callback() {
  return [this](const sdk::ProgressEvent& event) {
    if (core::InterruptSignal()) reporter_.RequestStop();
    return reporter_.Report(event);
  };
}

RunReport RunPipeline(const pipeline::SceneConfig& config, const GlobalOptions& global, const RunOptions& options) {
  const auto host = LoadPlugins(global);
  ToolProgress progress(global);
  RunReport report = run::StartRun(config, *host, progress.Callback(), options);
  progress.Finish();
  return report;
}

void FinishRun(const pipeline::SceneConfig& config, RunReport& report, double total_seconds, bool json,
               const RunOptions& options) {
  PrintSummary(run::FinishRun(config, report, total_seconds, options), json);
}

void PrintSummary(const run::RunSummary& summary, bool json) {
  if (json) {
    std::printf("%s\n", summary.json.dump(2).c_str());
    return;
  }
  std::printf("%s", pipeline::FormatSummary(summary.steps, summary.total_seconds).c_str());
}

void AddRunOptions(CLI::App& command, RunOptions& options) {
  command.add_flag("--keep-partial", options.keep_partial,
                   "On Ctrl-C (SIGINT) or SIGTERM, keep what was done in OUTPUT.partial; the previous output in "
                   "OUTPUT stays untouched either way");
  command.add_option("--from", options.from,
                     "optimise: take the optimiser's input (masks, P^s, frames) from OUTPUT/stages of the previous "
                     "run when the dataset and the segmenter, pointmap and associator settings are unchanged, so only "
                     "the optimiser runs again (docs/STAGES.md); segment (the default) runs every stage")
      ->check(CLI::IsMember({"segment", "optimise"}));
  command.add_option("--until", options.until,
                     "Stop after this stage: segment, pointmap, associate (masks, P^s and OUTPUT/stages, no field: "
                     "train it elsewhere with ccgs-train) or optimise")
      ->check(CLI::IsMember({"segment", "pointmap", "associate", "optimise"}));
}

}  // namespace ccgs::cli
