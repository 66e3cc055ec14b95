// `ccgs ablate CONFIG [--json]`: the CCGS paper's Table 3 on the config's dataset. Four runs of the
// config's pipeline that differ only in the association and the optimiser's plane terms:
//   baseline            video2d association, no plane regularisation, no split projection
//   +pointmap assoc.    pointmap association (CCGS), no plane terms
//   +plane reg.         pointmap association, L_plane
//   +split projection   pointmap association, L_plane and plane-projected splits (the full method)
// Each field is scored on the held-out views and ground truth (eval::EvaluateFieldOnDataset) and the
// table lists mIoU_s, mIoU_m, mIoU_3D, Chamfer and PSNR. Each run's outputs go to
// <output>/ablate/<row>/.
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "framework/cli/command.h"
#include "framework/cli/run_pipeline.h"
#include "framework/core/check.h"
#include "framework/core/timer.h"
#include "framework/eval/field_evaluation.h"
#include "framework/pipeline/scene_config.h"
#include "framework/report/run_report.h"

namespace ccgs::cli {
namespace fs = std::filesystem;
namespace {

struct AblateArgs {
  std::string config;
  double gamma = 0.5;
  int iterations = 0;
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

CommandAction Setup(CLI::App& command, const GlobalOptions& global) {
  auto args = std::make_shared<AblateArgs>();
  command.add_option("CONFIG", args->config, "Scene config (dataset with ground truth, segmenter, pointmap, "
                                             "optimizer sections)")
      ->required();
  command.add_option("--gamma", args->gamma, "mIoU_3D distance gamma in scene units")->capture_default_str();
  command.add_option("--iterations", args->iterations, "Optimiser iterations per run (0 = the config's)");
  command.add_flag("--json", args->json, "Print the table as JSON");
  return [&global, args]() {
    core::Timer total;
    CCGS_CHECK_INPUT(args->gamma > 0, "--gamma must be positive, got " << args->gamma);
    const pipeline::SceneConfig base = pipeline::LoadSceneConfig(args->config);
    CCGS_CHECK_INPUT(base.segmenter && base.pointmap && base.optimizer,
                     args->config << ": ccgs ablate needs segmenter, pointmap and optimizer sections");
    nlohmann::json rows = nlohmann::json::array();
    for (const Row& row : kRows) {
      pipeline::SceneConfig config = base;
      config.output = (fs::path(base.output) / "ablate" / row.name).string();
      config.exports.reset();
      config.associator = pipeline::StageConfig{row.associator, {}};
      if (base.associator && base.associator->plugin == row.associator) config.associator = base.associator;
      auto& options = config.optimizer->options;
      options["plane_regularization"] = row.plane_regularization ? "true" : "false";
      options["split_projection"] = row.split_projection ? "true" : "false";
      if (args->iterations > 0) options["iterations"] = std::to_string(args->iterations);
      config.Check();
      core::Timer timer;
      RunReport report = RunPipeline(config, global);
      CCGS_CHECK(report.result.has_field, "ablation row '" << row.name << "': the pipeline produced no field");
      eval::FieldEvaluationOptions eval_options;
      eval_options.miou3d.gamma = args->gamma;
      const auto evaluation = eval::EvaluateFieldOnDataset(report.result.field, *report.dataset, eval_options);
      nlohmann::json r = {{"row", row.name}, {"label", row.label}, {"associator", row.associator},
                          {"plane_regularization", row.plane_regularization},
                          {"split_projection", row.split_projection}, {"seconds", timer.Seconds()}};
      for (const auto& [name, value] : eval::FieldScoreFigures(evaluation.scores)) r[name] = value;
      rows.push_back(r);
    }
    // report.html beside the rows' outputs: the table as charts.
    nlohmann::json stages = nlohmann::json::array();
    for (const auto& r : rows) {
      stages.push_back({{"stage", r["row"]}, {"plugin", r["associator"]}, {"seconds", r["seconds"]}, {"brief", r["label"]}});
    }
    ::ccgs::report::RunReportOptions report_options;
    report_options.title = "ccgs ablate — " + args->config;
    report_options.ablation = {{"rows", rows}};
    ::ccgs::report::WriteReport(fs::path(base.output) / "ablate",
                                {{"config", args->config}, {"stages", stages}, {"total_seconds", total.Seconds()}},
                                report_options);
    if (args->json) {
      std::printf("%s\n", nlohmann::json({{"config", args->config}, {"gamma", args->gamma}, {"rows", rows},
                                          {"total_seconds", total.Seconds()}})
                              .dump(2)
                              .c_str());
      return 0;
    }
    auto value = [](const nlohmann::json& r, const char* key) { return r.contains(key) ? r[key].get<double>() : NAN; };
    std::printf("%-28s %8s %8s %8s %9s %7s\n", "", "mIoU_s", "mIoU_m", "mIoU_3D", "Chamfer", "PSNR");
    for (const auto& r : rows) {
      std::printf("%-28s %8.1f %8.1f %8.1f %9.4f %7.2f\n", r["label"].get<std::string>().c_str(), value(r, "miou_s"),
                  value(r, "miou_m"), value(r, "miou_3d"), value(r, "chamfer"), value(r, "psnr"));
    }
    std::printf("(%.0f s; outputs in %s)\n", total.Seconds(), (fs::path(base.output) / "ablate").string().c_str());
    return 0;
  };
}

}  // namespace

CCGS_REGISTER_COMMAND(ablate, "ablate",
                      "Runs the paper's Table 3 ablation (association, plane regularisation, split projection)", Setup);

}  // namespace ccgs::cli
