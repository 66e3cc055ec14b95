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
// JSON, which the report (<output>/ablate/report.html) renders. The controller is
// run::RunAblation (framework/run/ablation.h); this command parses its flags, gives it the scorer
// from eval/ and prints the table.
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "framework/cli/arguments.h"
#include "framework/cli/command.h"
#include "framework/cli/plugin_loading.h"
#include "framework/cli/run_pipeline.h"
#include "framework/core/check.h"
#include "framework/eval/field_evaluation.h"
#include "framework/pipeline/presets.h"
#include "framework/run/ablation.h"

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

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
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
    CCGS_CHECK_INPUT(args->gamma > 0, "--gamma must be positive, got " << args->gamma);
    run::AblationOptions options;
    options.config = args->config;
    options.iterations = args->iterations;
    options.scenes = SplitList(args->scenes);
    options.presets.clear();
    for (const std::string& name : SplitList(args->presets)) {
      try {
        options.presets.push_back(pipeline::ParsePreset(name));
      } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--presets: ") + e.what());
      }
    }
    for (const std::string& k : SplitList(args->plane_knn)) {
      int value = 0;
      try {
        value = std::stoi(k);
      } catch (const std::exception&) {
        throw UsageError("--plane-knn: '" + k + "' is not a whole number");
      }
      if (value < 3 || value > 64) throw UsageError("--plane-knn: " + k + " is outside [3, 64]");
      options.plane_knn.push_back(value);
    }
    CCGS_CHECK_INPUT(!options.presets.empty() || !options.plane_knn.empty(),
                     "--presets and --plane-knn name no rows to run");
    const auto host = LoadPlugins(global);
    ToolProgress progress(global);
    eval::FieldEvaluationOptions eval_options;
    eval_options.miou3d.gamma = args->gamma;
    const auto score = [&](const sdk::GaussianField& field, const io::Dataset& dataset) {
      progress.Finish();
      return eval::FieldScoreFigures(eval::EvaluateFieldOnDataset(field, dataset, eval_options).scores);
    };
    const run::AblationTable table = run::RunAblation(options, *host, progress.Callback(), score);
    const nlohmann::json& rows = table.rows;
    const std::vector<std::string>& scenes = options.scenes;
    if (args->json) {
      nlohmann::json out = {{"config", args->config}, {"gamma", args->gamma}, {"rows", rows},
                            {"total_seconds", table.seconds}};
      if (!table.scene_rows.empty()) out["scene_rows"] = table.scene_rows;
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
    std::printf("(%.0f s; report in %s)\n", table.seconds, table.report.string().c_str());
    return 0;
  };
}

}  // namespace

CCGS_REGISTER_COMMAND(ablate, "ablate",
                      "Runs the paper's Table 3 ablation (association, plane regularisation, split projection) "
                      "in the paper and ccgs presets",
                      Setup);

}  // namespace ccgs::cli
