#include "framework/run/ablation.h"

#include <cmath>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/output_paths.h"
#include "framework/core/timer.h"
#include "framework/pipeline/scene_config.h"
#include "framework/report/run_report.h"
#include "framework/run/run.h"

namespace ccgs::run {
namespace fs = std::filesystem;
namespace {

// One run of the table: a preset, a row and, for the k sweep, a plane_knn.
struct RowRun {
  pipeline::Preset preset;
  const AblationRow* row;
  int plane_knn = 0;  // 0: the preset's own
  std::string Name() const {
    return std::string(pipeline::PresetName(preset)) + "_" + row->name +
           (plane_knn ? "_k" + std::to_string(plane_knn) : "");
  }
  std::string Label() const {
    return std::string(pipeline::PresetName(preset)) + ": " + row->label +
           (plane_knn ? ", k = " + std::to_string(plane_knn) : "");
  }
};

nlohmann::json RunRow(const RowRun& run, const AblationOptions& options, const std::string& scene,
                      const fs::path& out_dir, const plugin::PluginHost& host, const sdk::ProgressCallback& progress,
                      const FieldScorer& score) {
  pipeline::SceneConfig config = pipeline::LoadSceneConfig(options.config, run.preset);
  CCGS_CHECK_INPUT(config.segmenter && config.pointmap && config.optimizer,
                   options.config.string() << ": an ablation needs segmenter, pointmap and optimizer sections");
  if (!scene.empty()) config.dataset.path = scene;
  config.output = (out_dir / run.Name()).string();
  config.exports.reset();
  if (!config.associator || config.associator->plugin != run.row->associator) {
    config.associator = pipeline::StageConfig{run.row->associator, {}, 0, {}};
    pipeline::ApplyPreset(run.preset, &config);
  }
  auto& optimiser = config.optimizer->options;
  optimiser["plane_regularization"] = run.row->plane_regularization ? "true" : "false";
  optimiser["split_projection"] = run.row->split_projection ? "true" : "false";
  if (run.plane_knn > 0) optimiser["plane_knn"] = std::to_string(run.plane_knn);
  if (options.iterations > 0) optimiser["iterations"] = std::to_string(options.iterations);
  config.Check();
  core::Timer timer;
  RunOptions in_memory;
  in_memory.write_outputs = false;
  RunState state = StartRun(config, host, progress, in_memory);
  CCGS_CHECK(state.result.has_field, "ablation row '" << run.Name() << "': the pipeline produced no field");
  const double seconds = timer.Seconds();
  nlohmann::json r = {{"row", run.Name()},
                      {"label", run.Label()},
                      {"preset", pipeline::PresetName(run.preset)},
                      {"associator", run.row->associator},
                      {"plane_regularization", run.row->plane_regularization},
                      {"split_projection", run.row->split_projection}};
  for (const auto& [name, value] : score(state.result.field, *state.dataset)) r[name] = value;
  r["seconds"] = seconds;
  if (run.plane_knn > 0) r["plane_knn"] = run.plane_knn;
  if (!scene.empty()) r["scene"] = scene;
  return r;
}

// The mean of every number the rows of one run share over the scenes; the rest from the first.
nlohmann::json Average(const std::vector<nlohmann::json>& per_scene) {
  nlohmann::json mean = per_scene.front();
  mean.erase("scene");
  mean["scenes"] = per_scene.size();
  for (const auto& item : per_scene.front().items()) {
    if (!item.value().is_number_float()) continue;
    double sum = 0;
    for (const auto& r : per_scene) sum += r.contains(item.key()) ? r[item.key()].get<double>() : NAN;
    mean[item.key()] = sum / static_cast<double>(per_scene.size());
  }
  return mean;
}

}  // namespace

const std::vector<AblationRow>& AblationRows() {
  static const std::vector<AblationRow> rows = {
      {"baseline", "baseline (video2d assoc.)", "org.ccgs.associator.video2d", false, false},
      {"pointmap", "+pointmap association", "org.ccgs.associator.pointmap", false, false},
      {"plane", "+plane regularisation", "org.ccgs.associator.pointmap", true, false},
      {"split", "+split projection", "org.ccgs.associator.pointmap", true, true},
  };
  return rows;
}

AblationTable RunAblation(const AblationOptions& options, const plugin::PluginHost& host,
                          const sdk::ProgressCallback& progress, const FieldScorer& score) {
  core::Timer total;
  CCGS_CHECK(score != nullptr, "run::RunAblation: no scorer");
  std::vector<RowRun> runs;
  for (const pipeline::Preset preset : options.presets)
    for (const AblationRow& row : AblationRows()) runs.push_back({preset, &row});
  for (const int k : options.plane_knn) {
    CCGS_CHECK_INPUT(k >= 3 && k <= 64, "plane_knn " << k << " is outside [3, 64]");
    runs.push_back({pipeline::Preset::kCcgs, &AblationRows().back(), k});
  }
  CCGS_CHECK_INPUT(!runs.empty(), "the ablation names no rows to run (no presets and no plane_knn values)");
  std::vector<std::string> scenes = options.scenes;
  if (scenes.empty()) scenes.push_back("");  // the config's own dataset
  const pipeline::SceneConfig base = pipeline::LoadSceneConfig(options.config);
  const fs::path ablate_dir = fs::path(base.output) / "ablate";
  // Every row's output lies in ablate_dir: checked against every dataset before the first row.
  std::vector<core::InputPath> inputs = RunInputs(base);
  for (const std::string& scene : scenes) {
    if (!scene.empty()) inputs.push_back({scene, "the dataset", true});
  }
  core::CheckOutputApart(ablate_dir, "output folder", inputs);

  AblationTable table;
  for (const RowRun& run : runs) {
    std::vector<nlohmann::json> per_scene;
    for (const std::string& scene : scenes) {
      const fs::path dir = scene.empty() ? ablate_dir : ablate_dir / fs::path(scene).filename();
      per_scene.push_back(RunRow(run, options, scene, dir, host, progress, score));
      if (!scene.empty()) table.scene_rows.push_back(per_scene.back());
    }
    table.rows.push_back(per_scene.size() == 1 ? per_scene.front() : Average(per_scene));
  }
  // ablate/report.html: the table as charts.
  core::EnsureWritableDirectory(ablate_dir);
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& r : table.rows) {
    stages.push_back({{"stage", r["row"]}, {"plugin", r["associator"]}, {"seconds", r["seconds"]}, {"brief", r["label"]}});
  }
  report::RunReportOptions report_options;
  report_options.title = "ccgs ablate — " + options.config.string();
  report_options.ablation = {{"rows", table.rows}};
  table.seconds = total.Seconds();
  report::WriteReport(ablate_dir,
                      {{"config", options.config.string()}, {"stages", stages}, {"total_seconds", table.seconds}},
                      report_options);
  table.report = ablate_dir / "report.html";
  return table;
}

}  // namespace ccgs::run
