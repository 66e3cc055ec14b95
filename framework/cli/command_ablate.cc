// `ccgs ablate CONFIG [--json]`: the CCGS paper's Table 3 on the config's dataset, in both presets
// (`paper`: the paper as written; `ccgs`: this project's method; docs/DEVIATIONS.md). Four runs per
// preset of the config's pipeline that differ only in the association and the optimiser's plane
// terms:
//   baseline            video2d association, no plane regularisation, no split projection
//                       (Gaussian Grouping's recipe: 2D-tracked masks, no planes)
//   +pointmap assoc.    pointmap association (adjacent frames under `paper`, the accumulated
//                       field under `ccgs`), no plane terms
//   +plane reg.         pointmap association, L_plane
//   +split projection   pointmap association, L_plane and plane-projected splits (the full method)
// --plane-knn K1,K2,… adds the full method (ccgs preset) at each plane_knn (the paper's k figure);
// --scenes A,B,… runs every row on each dataset folder and averages the figures (the paper
// averages 7 scenes). Each field is scored on the held-out views and ground truth
// (eval::EvaluateFieldOnDataset): mIoU_s, mIoU_m, mIoU_3D, Chamfer and PSNR. The rows are plain
// JSON, which the report (<output>/ablate/report.html) renders.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "framework/cli/arguments.h"
#include "framework/cli/command.h"
#include "framework/cli/run_pipeline.h"
#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/timer.h"
#include "framework/eval/field_evaluation.h"
#include "framework/pipeline/presets.h"
#include "framework/pipeline/scene_config.h"
#include "framework/report/run_report.h"

namespace ccgs::cli {
namespace fs = std::filesystem;
namespace {

struct AblateArgs {
  std::string config;
  double gamma = 0.5;
  int iterations = 0;
  std::string presets = "paper,ccgs";
  std::string scenes;
  std::string plane_knn;
  bool json = false;
};

struct Row {
  const char* name;
  const char* label;
  const char* associator;
  bool plane_regularization;
  bool split_projection;
};

constexpr Row kRows[] = {
    {"baseline", "baseline (video2d assoc.)", "org.ccgs.associator.video2d", false, false},
    {"pointmap", "+pointmap association", "org.ccgs.associator.pointmap", false, false},
    {"plane", "+plane regularisation", "org.ccgs.associator.pointmap", true, false},
    {"split", "+split projection", "org.ccgs.associator.pointmap", true, true},
};

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

// One run of the table: a preset, a row and, for the k sweep, a plane_knn.
struct Run {
  pipeline::Preset preset;
  const Row* row;
  int plane_knn = 0;  // 0: the preset's own
  std::string Name() const {
    return std::string(pipeline::PresetName(preset)) + "_" + row->name + (plane_knn ? "_k" + std::to_string(plane_knn) : "");
  }
  std::string Label() const {
    return std::string(pipeline::PresetName(preset)) + ": " + row->label +
           (plane_knn ? ", k = " + std::to_string(plane_knn) : "");
  }
};

nlohmann::json RunRow(const Run& run, const AblateArgs& args, const std::string& scene, const fs::path& out_dir,
                      const GlobalOptions& global) {
  pipeline::SceneConfig config = pipeline::LoadSceneConfig(args.config, run.preset);
  CCGS_CHECK_INPUT(config.segmenter && config.pointmap && config.optimizer,
                   args.config << ": ccgs ablate needs segmenter, pointmap and optimizer sections");
  if (!scene.empty()) config.dataset.path = scene;
  config.output = (out_dir / run.Name()).string();
  config.exports.reset();
  if (!config.associator || config.associator->plugin != run.row->associator) {
    config.associator = pipeline::StageConfig{run.row->associator, {}, 0, {}};
    pipeline::ApplyPreset(run.preset, &config);
  }
  auto& options = config.optimizer->options;
  options["plane_regularization"] = run.row->plane_regularization ? "true" : "false";
  options["split_projection"] = run.row->split_projection ? "true" : "false";
  if (run.plane_knn > 0) options["plane_knn"] = std::to_string(run.plane_knn);
  if (args.iterations > 0) options["iterations"] = std::to_string(args.iterations);
  config.Check();
  core::Timer timer;
  // A row keeps its figures, not its outputs: nothing is staged or written (`ccgs run` on the same
  // config with the row's options gives the folder).
  RunOptions in_memory;
  in_memory.write_outputs = false;
  RunReport report = RunPipeline(config, global, in_memory);
  CCGS_CHECK(report.result.has_field, "ablation row '" << run.Name() << "': the pipeline produced no field");
  eval::FieldEvaluationOptions eval_options;
  eval_options.miou3d.gamma = args.gamma;
  const auto evaluation = eval::EvaluateFieldOnDataset(report.result.field, *report.dataset, eval_options);
  nlohmann::json r = {{"row", run.Name()},
                      {"label", run.Label()},
                      {"preset", pipeline::PresetName(run.preset)},
                      {"associator", run.row->associator},
                      {"plane_regularization", run.row->plane_regularization},
                      {"split_projection", run.row->split_projection},
                      {"seconds", timer.Seconds()}};
  if (run.plane_knn > 0) r["plane_knn"] = run.plane_knn;
  if (!scene.empty()) r["scene"] = scene;
  for (const auto& [name, value] : eval::FieldScoreFigures(evaluation.scores)) r[name] = value;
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

CommandAction Setup(CLI::App& command, const GlobalOptions& global) {
  auto args = std::make_shared<AblateArgs>();
  command.add_option("CONFIG", args->config, "Scene config (dataset with ground truth, segmenter, pointmap, "
                                             "optimizer sections)")
      ->required();
  command.add_option("--gamma", args->gamma, "mIoU_3D distance gamma in scene units")->capture_default_str();
  command.add_option("--iterations", args->iterations, "Optimiser iterations per run (0 = the preset's or config's)");
  command.add_option("--presets", args->presets, "Presets whose rows run: paper, ccgs or both")->capture_default_str();
  command.add_option("--scenes", args->scenes,
                     "Comma-separated dataset folders: every row runs on each and the figures are averaged");
  command.add_option("--plane-knn", args->plane_knn,
                     "Comma-separated plane_knn values (e.g. 4,8,12,16,20): the full method (ccgs preset) at each");
  command.add_flag("--json", args->json, "Print the table as JSON");
  return [&global, args]() {
    core::Timer total;
    CCGS_CHECK_INPUT(args->gamma > 0, "--gamma must be positive, got " << args->gamma);
    std::vector<Run> runs;
    for (const std::string& name : SplitList(args->presets)) {
      pipeline::Preset preset;
      try {
        preset = pipeline::ParsePreset(name);
      } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--presets: ") + e.what());
      }
      for (const Row& row : kRows) runs.push_back({preset, &row});
    }
    for (const std::string& k : SplitList(args->plane_knn)) {
      int value = 0;
      try {
        value = std::stoi(k);
      } catch (const std::exception&) {
        throw UsageError("--plane-knn: '" + k + "' is not a whole number");
      }
      if (value < 3 || value > 64) throw UsageError("--plane-knn: " + k + " is outside [3, 64]");
      runs.push_back({pipeline::Preset::kCcgs, &kRows[3], value});
    }
    CCGS_CHECK_INPUT(!runs.empty(), "--presets and --plane-knn name no rows to run");
    std::vector<std::string> scenes = SplitList(args->scenes);
    if (scenes.empty()) scenes.push_back("");  // the config's own dataset
    const pipeline::SceneConfig base = pipeline::LoadSceneConfig(args->config);
    const fs::path ablate_dir = fs::path(base.output) / "ablate";
    // Every row's output lies in ablate_dir: checked against every dataset before the first row.
    std::vector<core::InputPath> inputs = run::RunInputs(base);
    for (const std::string& scene : scenes) {
      if (!scene.empty()) inputs.push_back({scene, "the dataset", true});
    }
    core::CheckOutputApart(ablate_dir, "output folder", inputs);

    nlohmann::json rows = nlohmann::json::array();
    nlohmann::json scene_rows = nlohmann::json::array();
    for (const Run& run : runs) {
      std::vector<nlohmann::json> per_scene;
      for (const std::string& scene : scenes) {
        const fs::path dir = scene.empty() ? ablate_dir : ablate_dir / fs::path(scene).filename();
        per_scene.push_back(RunRow(run, *args, scene, dir, global));
        if (!scene.empty()) scene_rows.push_back(per_scene.back());
      }
      rows.push_back(per_scene.size() == 1 ? per_scene.front() : Average(per_scene));
    }
    // ablate/report.html: the table as charts. The rows keep their figures only (RunRow).
    core::EnsureWritableDirectory(ablate_dir);
    nlohmann::json stages = nlohmann::json::array();
    for (const auto& r : rows) {
      stages.push_back({{"stage", r["row"]}, {"plugin", r["associator"]}, {"seconds", r["seconds"]}, {"brief", r["label"]}});
    }
    ::ccgs::report::RunReportOptions report_options;
    report_options.title = "ccgs ablate — " + args->config;
    report_options.ablation = {{"rows", rows}};
    ::ccgs::report::WriteReport(ablate_dir, {{"config", args->config}, {"stages", stages}, {"total_seconds", total.Seconds()}},
                                report_options);
    if (args->json) {
      nlohmann::json out = {{"config", args->config}, {"gamma", args->gamma}, {"rows", rows},
                            {"total_seconds", total.Seconds()}};
      if (!scene_rows.empty()) out["scene_rows"] = scene_rows;
      std::printf("%s\n", out.dump(2).c_str());
      return 0;
    }
    auto value = [](const nlohmann::json& r, const char* key) { return r.contains(key) ? r[key].get<double>() : NAN; };
    if (scenes.size() > 1) std::printf("mean over %zu scenes\n", scenes.size());
    std::printf("%-40s %8s %8s %8s %9s %7s\n", "", "mIoU_s", "mIoU_m", "mIoU_3D", "Chamfer", "PSNR");
    for (const auto& r : rows) {
      std::printf("%-40s %8.1f %8.1f %8.1f %9.4f %7.2f\n", r["label"].get<std::string>().c_str(), value(r, "miou_s"),
                  value(r, "miou_m"), value(r, "miou_3d"), value(r, "chamfer"), value(r, "psnr"));
    }
    std::printf("(%.0f s; report in %s)\n", total.Seconds(), (ablate_dir / "report.html").string().c_str());
    return 0;
  };
}

}  // namespace

CCGS_REGISTER_COMMAND(ablate, "ablate",
                      "Runs the paper's Table 3 ablation (association, plane regularisation, split projection) "
                      "in the paper and ccgs presets",
                      Setup);

}  // namespace ccgs::cli
