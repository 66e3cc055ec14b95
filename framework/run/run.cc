#include "framework/run/run.h"

#include <optional>

#include "exporters/registry/registry.h"
#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/interrupt.h"
#include "framework/core/log.h"
#include "framework/core/progress.h"
#include "framework/core/staged_output.h"
#include "framework/core/timer.h"
#include "framework/pipeline/stage_cache.h"
#include "framework/report/progress_log.h"
#include "framework/report/run_report.h"
#include "framework/run/run_outputs.h"
#include "framework/scene/scene_graph.h"

namespace ccgs::run {
namespace {

nlohmann::json FiguresJson(const sdk::Figures& figures) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [name, value] : figures) j[name] = value;
  return j;
}

// summary.json's content: the config, every step with its figures, files, totals.
nlohmann::json SummaryJson(const pipeline::SceneConfig& config, const RunState& state, double total_seconds) {
  nlohmann::json steps = nlohmann::json::array();
  for (const auto& s : state.steps) {
    steps.push_back({{"stage", s.stage},
                     {"plugin", s.plugin},
                     {"seconds", s.seconds},
                     {"brief", s.summary.brief},
                     {"figures", FiguresJson(s.summary.figures)}});
  }
  return {{"config", config.source.string()},
          {"preset", pipeline::PresetName(config.preset)},
          {"dataset", state.dataset ? state.dataset->path() : config.dataset.path},
          {"output", config.output},
          {"stages", steps},
          {"files", state.files},
          {"stopped_early", state.stopped_early},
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
  if (!options.keep_partial || !options.write_outputs) {
    core::ThrowIfInterrupted(config.output + ": the previous output is unchanged");
  }
}

// --from / --until, checked before anything runs (the command line has checked their spelling).
void CheckRunControl(const pipeline::SceneConfig& config, const RunOptions& options) {
  using pipeline::Stage;
  const Stage from = options.from.empty() ? Stage::kSegment : pipeline::ParseStage(options.from, "--from");
  CCGS_CHECK_INPUT(from == Stage::kSegment || from == Stage::kOptimise,
                   "--from " << options.from << ": a run starts from segment (every stage) or optimise (the stage "
                             << "folder holds the optimiser's input, not the stages between)");
  if (from == Stage::kOptimise) {
    CCGS_CHECK_INPUT(config.optimizer, config.source.string() << ": --from optimise needs an 'optimizer' stage");
  }
  if (!options.until.empty()) {
    CCGS_CHECK_INPUT(pipeline::ParseStage(options.until, "--until") >= from,
                     "--until " << options.until << " comes before --from " << options.from);
  }
}

}  // namespace

std::vector<core::InputPath> RunInputs(const pipeline::SceneConfig& config) {
  std::vector<core::InputPath> inputs = {{config.dataset.path, "the dataset", true},
                                         {config.source, "the config", false},
                                         {config.field, "the field", false},
                                         {config.dataset.instance_ground_truth, "the instance ground truth", true}};
  const std::pair<const char*, const std::optional<pipeline::StageConfig>*> stages[] = {
      {"segmenter", &config.segmenter}, {"pointmap", &config.pointmap}, {"associator", &config.associator},
      {"optimizer", &config.optimizer}};
  for (const auto& [role, stage] : stages) {
    if (!*stage) continue;
    for (const auto& [key, value] : (*stage)->options) {
      for (const std::string& text : value.values) {
        std::error_code ec;
        if (text.empty() || text.size() > 4096 || !std::filesystem::exists(text, ec)) continue;
        inputs.push_back({text, std::string("the ") + role + " option '" + key + "'", true});
      }
    }
  }
  return inputs;
}

const std::filesystem::path& RunState::staging() const {
  CCGS_CHECK(output, "the run writes no outputs, or was already finished");
  return output->path();
}

RunState StartRun(const pipeline::SceneConfig& config, const plugin::PluginHost& host,
                  const sdk::ProgressCallback& progress, const RunOptions& options) {
  RunState state;
  CheckRunControl(config, options);
  if (options.write_outputs) {
    CheckExportFormats(config);
    core::CheckOutputApart(config.output, "output folder", RunInputs(config));
    state.output = std::make_unique<core::StagedOutput>(config.output, "run");
  }
  // The loss curves of report.html, written as training goes so a running job can be watched
  // (in the staging folder until the run commits; `ccgs view` looks there too).
  std::unique_ptr<report::ProgressLog> progress_log;
  if (state.output) progress_log = std::make_unique<report::ProgressLog>(state.output->path() / "progress.jsonl");
  // A signal asks the running stage to stop early.
  auto stage_progress = [&](const sdk::ProgressEvent& event) {
    if (progress_log) progress_log->Append(event);
    const bool go_on = progress ? progress(event) : true;
    return go_on && !core::InterruptSignal();
  };

  core::Timer timer;
  state.dataset = io::OpenDataset(config.dataset);
  state.dataset->CheckFrameFiles();
  state.frames = state.dataset->LoadFrames(io::Split::kTrain);
  state.steps.push_back({"load", "", timer.Seconds(),
                         {std::to_string(state.frames.size()) + " training frames (" + state.dataset->layout() + ")",
                          {{"frames", double(state.frames.size())}}}});
  core::ThrowIfInterrupted(config.output + ": the previous output is unchanged");

  // What the optimiser's input depends on: a stage folder written with the same fingerprint stands
  // in for the stages before the optimiser (--from optimise).
  const stages::Fingerprint fingerprint = pipeline::OptimiserInputFingerprint(config, state.frames);
  std::optional<sdk::AssociationResult> reused;
  if (options.from == "optimise") reused = pipeline::ReuseAssociation(config.output, fingerprint);

  pipeline::PipelineRunner runner(host, stage_progress);
  pipeline::RunControl control{options.until, reused ? &*reused : nullptr, {}};
  const io::Dataset& dataset = *state.dataset;
  control.labels_of_stored_image = [&dataset](const sdk::Frame& frame, const sdk::LabelImage& labels) {
    return dataset.LabelsOfStoredImage(static_cast<int>(frame.index), labels);
  };
  state.result = runner.Run(config, state.frames, control);
  StopIfInterrupted(config, options);
  state.stopped_early = state.result.stopped_early;
  state.steps.insert(state.steps.end(), state.result.stages.begin(), state.result.stages.end());
  if (!state.output) return state;

  const std::filesystem::path staging = state.output->path();
  timer.Restart();
  state.files = WriteRunOutputs(state.result, state.frames, staging);
  // The optimiser's input, so that a later run (--from optimise) or ccgs-train can start from it.
  if (!state.result.association.masks.empty() && !state.result.stopped_early) {
    const std::vector<sdk::Frame> held_out = state.dataset->LoadFrames(io::Split::kTest);
    pipeline::StoreOptimiserInput(staging / stages::kStagesFolder, config, state.frames, held_out,
                                  state.result.association, fingerprint);
    state.files.push_back((std::filesystem::path(stages::kStagesFolder) / stages::kOptimiserInputManifest).string());
  }
  state.steps.push_back(
      {"write", "", timer.Seconds(), {std::to_string(state.files.size()) + " outputs in " + config.output, {}}});
  StopIfInterrupted(config, options);

  if (config.exports && state.result.has_field) {
    timer.Restart();
    exporters::ExportOptions export_options;
    export_options.out_dir = staging / "export";
    export_options.per_object = config.exports->per_object;
    scene::SceneGraph graph(state.result.field);
    graph.set_up(state.result.up);
    const exporters::ExportSummary exported = exporters::ExportScene(graph, config.exports->formats, export_options);
    for (const auto& f : exported.files) state.files.push_back(std::filesystem::relative(f.path, staging).string());
    state.files.push_back(std::filesystem::relative(exported.objects_json, staging).string());
    state.steps.push_back({"export", "", timer.Seconds(),
                           {std::to_string(exported.files.size()) + " files, " +
                                std::to_string(graph.objects().size()) + " objects",
                            {{"files", double(exported.files.size())}}}});
  }
  return state;
}

RunSummary FinishRun(const pipeline::SceneConfig& config, RunState& state, double total_seconds,
                     const RunOptions& options) {
  CCGS_CHECK(state.output, config.output << ": the run's output was already finished, or is not written");
  RunSummary summary;
  summary.json = SummaryJson(config, state, total_seconds);
  summary.steps = state.steps;
  summary.total_seconds = total_seconds;
  core::WriteStreamAtomically(state.output->path() / "summary.json",
                              [&](std::ostream& out) { out << summary.json.dump(2) << "\n"; }, false);
  try {
    report::RunReportOptions report_options;
    report_options.title = options.report_title.empty()
                               ? "ccgs report — " + std::filesystem::path(config.output).filename().string()
                               : options.report_title;
    report::WriteRunReport(state.output->path(), report_options);
  } catch (const Error& e) {
    // The report is part of the output: a run whose report cannot be written (a full disk, say)
    // fails, and the previous complete output, report included, stays as it was.
    throw Error(config.output + ": report.html could not be written (" + e.what() +
                "); the previous output is unchanged");
  }
  if (const int signal = core::InterruptSignal()) {
    std::string message = config.output + ": the previous output is unchanged";
    if (options.keep_partial) {
      const std::filesystem::path partial = state.output->KeepAs(config.output + ".partial");
      message += "; the partial result is in " + partial.string();
    }
    throw core::Interrupted(signal, message);
  }
  state.output->Commit();
  state.output.reset();
  summary.output = config.output;
  return summary;
}

RunSummary RunScene(const pipeline::SceneConfig& config, const plugin::PluginHost& host,
                    const sdk::ProgressCallback& progress, const RunOptions& options) {
  CCGS_CHECK(options.write_outputs, "RunScene writes the result folder; use StartRun for an in-memory run");
  core::Timer total;
  // Failures name the output folder, never the staging folder they happened in.
  try {
    RunState state = StartRun(config, host, progress, options);
    return FinishRun(config, state, total.Seconds(), options);
  } catch (const core::Interrupted& e) {
    throw core::Interrupted(e.signal(), core::StagedOutput::InUserTerms(e.what()));
  } catch (const InputError& e) {
    throw InputError(core::StagedOutput::InUserTerms(e.what()));
  } catch (const Error& e) {
    throw Error(core::StagedOutput::InUserTerms(e.what()));
  }
}

}  // namespace ccgs::run
