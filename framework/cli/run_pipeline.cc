#include "framework/cli/run_pipeline.h"

#include <cstdio>

#include "exporters/registry/registry.h"
#include "framework/cli/plugin_loading.h"
#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/interrupt.h"
#include "framework/core/log.h"
#include "framework/core/progress.h"
#include "framework/core/timer.h"
#include "framework/pipeline/run_outputs.h"
#include "framework/report/progress_log.h"
#include "framework/report/run_report.h"
#include "framework/scene/scene_graph.h"

namespace ccgs::cli {
namespace {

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
          {"preset", pipeline::PresetName(config.preset)},
          {"dataset", report.dataset ? report.dataset->path() : config.dataset.path},
          {"output", config.output},
          {"stages", steps},
          {"files", report.files},
          {"stopped_early", report.stopped_early},
          {"total_seconds", total_seconds},
          {"peak_memory_bytes", core::PeakMemoryBytes()}};
}

// The export formats a config names, checked before anything runs (an unknown name found after
// training would waste the run).
void CheckExportFormats(const pipeline::SceneConfig& config) {
  if (!config.exports) return;
  for (const std::string& format : config.exports->formats) {
    if (format == "all") continue;
    try {
      exporters::BuiltinExporters().Get(format);
    } catch (const InputError& e) {
      throw InputError(config.source.string() + ": 'export.formats': " + e.what());
    }
  }
}

// After a stage loop returns: a signal turns into core::Interrupted unless the partial result is
// to be kept, in which case the run goes on to write it (FinishRun then keeps it aside).
void StopIfInterrupted(const pipeline::SceneConfig& config, const RunOptions& options) {
  if (!options.keep_partial) core::ThrowIfInterrupted(config.output + ": the previous output is unchanged");
}

}  // namespace

RunReport RunPipeline(const pipeline::SceneConfig& config, const GlobalOptions& global, const RunOptions& options) {
  CheckExportFormats(config);
  RunReport report;
  report.output = std::make_unique<core::StagedOutput>(config.output, "run");
  const std::filesystem::path staging = report.output->path();

  core::ProgressReporter reporter(global.quiet ? core::ProgressReporter::Style::kSilent
                                               : core::ProgressReporter::Style::kAuto);
  // The loss curves of report.html, written as training goes so a running job can be watched
  // (in the staging folder until the run commits; `ccgs view` looks there too).
  ::ccgs::report::ProgressLog progress_log(staging / "progress.jsonl");
  // A signal asks the running stage to stop early.
  auto progress = [&](const sdk::ProgressEvent& event) {
    if (core::InterruptSignal()) reporter.RequestStop();
    progress_log.Append(event);
    return reporter.Report(event);
  };

  core::Timer timer;
  report.dataset = io::OpenDataset(config.dataset);
  report.dataset->CheckFrameFiles();
  report.frames = report.dataset->LoadFrames(io::Split::kTrain);
  report.steps.push_back({"load", "", timer.Seconds(),
                          {std::to_string(report.frames.size()) + " training frames (" + report.dataset->layout() +
                               ")",
                           {{"frames", double(report.frames.size())}}}});
  core::ThrowIfInterrupted(config.output + ": the previous output is unchanged");

  const auto host = LoadPlugins(global);
  pipeline::PipelineRunner runner(*host, progress);
  report.result = runner.Run(config, report.frames);
  reporter.Finish();
  StopIfInterrupted(config, options);
  report.stopped_early = report.result.stopped_early;
  report.steps.insert(report.steps.end(), report.result.stages.begin(), report.result.stages.end());

  timer.Restart();
  report.files = pipeline::WriteRunOutputs(report.result, report.frames, staging);
  report.steps.push_back(
      {"write", "", timer.Seconds(), {std::to_string(report.files.size()) + " outputs in " + config.output, {}}});
  StopIfInterrupted(config, options);

  if (config.exports && report.result.has_field) {
    timer.Restart();
    exporters::ExportOptions export_options;
    export_options.out_dir = staging / "export";
    export_options.per_object = config.exports->per_object;
    const scene::SceneGraph graph(report.result.field);
    const exporters::ExportSummary exported = exporters::ExportScene(graph, config.exports->formats, export_options);
    for (const auto& f : exported.files) {
      report.files.push_back(std::filesystem::relative(f.path, staging).string());
    }
    report.files.push_back(std::filesystem::relative(exported.objects_json, staging).string());
    report.steps.push_back({"export", "", timer.Seconds(),
                            {std::to_string(exported.files.size()) + " files, " +
                                 std::to_string(graph.objects().size()) + " objects",
                             {{"files", double(exported.files.size())}}}});
  }
  return report;
}

void FinishRun(const pipeline::SceneConfig& config, RunReport& report, double total_seconds, bool json,
               const RunOptions& options) {
  CCGS_CHECK(report.output, config.output << ": the run's output was already finished");
  const nlohmann::json summary = SummaryJson(config, report, total_seconds);
  core::WriteStreamAtomically(report.output->path() / "summary.json",
                              [&](std::ostream& out) { out << summary.dump(2) << "\n"; }, false);
  try {
    ::ccgs::report::RunReportOptions report_options;
    report_options.title = "ccgs report — " + std::filesystem::path(config.output).filename().string();
    ::ccgs::report::WriteRunReport(report.output->path(), report_options);
  } catch (const Error& e) {
    // The run's results are written; a report that cannot be made should not turn them into a failure.
    CCGS_WARN("report.html not written: " << e.what());
  }
  if (const int signal = core::InterruptSignal()) {
    std::string message = config.output + ": the previous output is unchanged";
    if (options.keep_partial) {
      const std::filesystem::path partial = report.output->KeepAs(config.output + ".partial");
      message += "; the partial result is in " + partial.string();
    }
    throw core::Interrupted(signal, message);
  }
  report.output->Commit();
  report.output.reset();
  if (json) {
    std::printf("%s\n", summary.dump(2).c_str());
    return;
  }
  std::printf("%s", pipeline::FormatSummary(report.steps, total_seconds).c_str());
}

void AddRunOptions(CLI::App& command, RunOptions& options) {
  command.add_flag("--keep-partial", options.keep_partial,
                   "On Ctrl-C (SIGINT) or SIGTERM, keep what was done in OUTPUT.partial; the previous output in "
                   "OUTPUT stays untouched either way");
}

}  // namespace ccgs::cli
