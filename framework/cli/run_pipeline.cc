#include "framework/cli/run_pipeline.h"

#include <csignal>
#include <cstdio>

#include "exporters/registry/registry.h"
#include "framework/cli/plugin_loading.h"
#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/progress.h"
#include "framework/core/timer.h"
#include "framework/pipeline/run_outputs.h"
#include "framework/scene/scene_graph.h"

namespace ccgs::cli {
namespace {

volatile std::sig_atomic_t g_interrupted = 0;
void OnInterrupt(int) { g_interrupted = 1; }

nlohmann::json FiguresJson(const sdk::Figures& figures) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, value] : figures) j[name] = value;
  return j;
}

// summary.json's content: the config, every step with its figures, files, totals.
nlohmann::json SummaryJson(const pipeline::SceneConfig& config, const RunReport& report, double total_seconds) {
  nlohmann::json steps = nlohmann::json::array();
  for (const auto& s : report.steps) {
    steps.push_back({{"stage", s.stage},
                     {"plugin", s.plugin},
                     {"seconds", s.seconds},
                     {"brief", s.summary.brief},
                     {"figures", FiguresJson(s.summary.figures)}});
  }
  return {{"config", config.source.string()},
          {"dataset", report.dataset ? report.dataset->path() : config.dataset.path},
          {"output", config.output},
          {"stages", steps},
          {"files", report.files},
          {"stopped_early", report.stopped_early},
          {"total_seconds", total_seconds},
          {"peak_memory_bytes", core::PeakMemoryBytes()}};
}

void WriteSummary(const pipeline::SceneConfig& config, const nlohmann::json& summary) {
  core::WriteStreamAtomically(std::filesystem::path(config.output) / "summary.json",
                              [&](std::ostream& out) { out << summary.dump(2) << "\n"; }, false);
}

}  // namespace

RunReport RunPipeline(const pipeline::SceneConfig& config, const GlobalOptions& global) {
  core::ProgressReporter reporter(global.quiet ? core::ProgressReporter::Style::kSilent
                                               : core::ProgressReporter::Style::kAuto);
  // Ctrl-C asks the running stage to stop early and keep what it has.
  g_interrupted = 0;
  auto previous_handler = std::signal(SIGINT, OnInterrupt);
  auto progress = [&](const sdk::ProgressEvent& event) {
    if (g_interrupted) reporter.RequestStop();
    return reporter.Report(event);
  };

  RunReport report;
  core::Timer timer;
  report.dataset = io::OpenDataset(config.dataset);
  report.frames = report.dataset->LoadFrames(io::Split::kTrain);
  report.steps.push_back({"load", "", timer.Seconds(),
                          {std::to_string(report.frames.size()) + " training frames (" + report.dataset->layout() +
                               ")",
                           {{"frames", double(report.frames.size())}}}});

  const auto host = LoadPlugins(global);
  pipeline::PipelineRunner runner(*host, progress);
  report.result = runner.Run(config, report.frames);
  reporter.Finish();
  std::signal(SIGINT, previous_handler);
  report.stopped_early = report.result.stopped_early;
  report.steps.insert(report.steps.end(), report.result.stages.begin(), report.result.stages.end());

  timer.Restart();
  report.files = pipeline::WriteRunOutputs(report.result, report.frames, config.output);
  report.steps.push_back(
      {"write", "", timer.Seconds(), {std::to_string(report.files.size()) + " outputs in " + config.output, {}}});

  if (config.exports && report.result.has_field) {
    timer.Restart();
    exporters::ExportOptions options;
    options.out_dir = std::filesystem::path(config.output) / "export";
    options.per_object = config.exports->per_object;
    const scene::SceneGraph graph(report.result.field);
    const exporters::ExportSummary exported = exporters::ExportScene(graph, config.exports->formats, options);
    for (const auto& f : exported.files) {
      report.files.push_back(std::filesystem::relative(f.path, config.output).string());
    }
    report.files.push_back(std::filesystem::relative(exported.objects_json, config.output).string());
    report.steps.push_back({"export", "", timer.Seconds(),
                            {std::to_string(exported.files.size()) + " files, " +
                                 std::to_string(graph.objects().size()) + " objects",
                             {{"files", double(exported.files.size())}}}});
  }
  return report;
}

void FinishRun(const pipeline::SceneConfig& config, const RunReport& report, double total_seconds, bool json) {
  const nlohmann::json summary = SummaryJson(config, report, total_seconds);
  WriteSummary(config, summary);
  if (json) {
    std::printf("%s\n", summary.dump(2).c_str());
    return;
  }
  std::printf("%s", pipeline::FormatSummary(report.steps, total_seconds).c_str());
  if (report.stopped_early) std::printf("stopped early: outputs hold what was done so far\n");
}

}  // namespace ccgs::cli
