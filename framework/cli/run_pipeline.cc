#include "framework/cli/run_pipeline.h"

#include <csignal>

#include "framework/cli/plugin_loading.h"
#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/core/progress.h"
#include "framework/core/timer.h"
#include "framework/io/dataset.h"
#include "framework/pipeline/run_outputs.h"
#include "framework/pipeline/runner.h"

namespace ccgs::cli {
namespace {

volatile std::sig_atomic_t g_interrupted = 0;
void OnInterrupt(int) { g_interrupted = 1; }

nlohmann::json FiguresJson(const sdk::Figures& figures) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, value] : figures) j[name] = value;
  return j;
}

}  // namespace

RunReport RunPipeline(const pipeline::SceneConfig& config, const GlobalOptions& global) {
  core::Timer total;
  core::ProgressReporter reporter(global.quiet ? core::ProgressReporter::Style::kSilent
                                               : core::ProgressReporter::Style::kAuto);
  // Ctrl-C asks the running stage to stop early and keep what it has.
  g_interrupted = 0;
  auto previous_handler = std::signal(SIGINT, OnInterrupt);
  auto progress = [&](const sdk::ProgressEvent& event) {
    if (g_interrupted) reporter.RequestStop();
    return reporter.Report(event);
  };

  std::vector<pipeline::StageRecord> steps;
  core::Timer timer;
  const auto dataset = io::OpenDataset(config.dataset);
  const std::vector<sdk::Frame> frames = dataset->LoadFrames(io::Split::kTrain);
  steps.push_back({"load", "", timer.Seconds(),
                   {std::to_string(frames.size()) + " training frames (" + dataset->layout() + ")",
                    {{"frames", double(frames.size())}}}});

  const auto host = LoadPlugins(global);
  pipeline::PipelineRunner runner(*host, progress);
  pipeline::PipelineResult result = runner.Run(config, frames);
  reporter.Finish();
  std::signal(SIGINT, previous_handler);
  steps.insert(steps.end(), result.stages.begin(), result.stages.end());

  timer.Restart();
  const std::vector<std::string> files = pipeline::WriteRunOutputs(result, frames, config.output);
  steps.push_back({"write", "", timer.Seconds(), {std::to_string(files.size()) + " outputs in " + config.output, {}}});

  RunReport report;
  report.stopped_early = result.stopped_early;
  report.table = pipeline::FormatSummary(steps, total.Seconds());
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& s : steps) {
    stages.push_back({{"stage", s.stage},
                      {"plugin", s.plugin},
                      {"seconds", s.seconds},
                      {"brief", s.summary.brief},
                      {"figures", FiguresJson(s.summary.figures)}});
  }
  report.summary = {{"config", config.source.string()},
                    {"dataset", dataset->path()},
                    {"output", config.output},
                    {"stages", stages},
                    {"files", files},
                    {"stopped_early", result.stopped_early},
                    {"total_seconds", total.Seconds()},
                    {"peak_memory_bytes", core::PeakMemoryBytes()}};
  core::WriteStreamAtomically(std::filesystem::path(config.output) / "summary.json",
                              [&](std::ostream& out) { out << report.summary.dump(2) << "\n"; }, false);
  return report;
}

}  // namespace ccgs::cli
