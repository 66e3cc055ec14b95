// `ccgs eval field FIELD --dataset DIR [--json]`: scores a Gaussian segmentation field on a
// dataset's held-out frames — PSNR and SSIM of the re-rendered views, mIoU_s and mIoU_m of the
// rendered segmentation against the instance masks, mIoU_3D (gamma in scene units) and Chamfer
// distance against the labelled ground-truth point cloud — and optionally writes the renders. With
// --align, the 3D metrics are taken after a similarity that brings the field into the ground
// truth's frame (the reconstruction's camera centres against the dataset's).
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "framework/cli/arguments.h"
#include "framework/cli/command.h"
#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/timer.h"
#include "framework/eval/field_evaluation.h"
#include "framework/io/dataset.h"
#include "framework/io/image_io.h"
#include "framework/report/run_report.h"
#include "framework/scene/field_ply.h"

namespace ccgs::cli {
namespace fs = std::filesystem;
namespace {

struct EvalFieldArgs {
  std::string field;
  std::string dataset;
  std::string size;
  int test_every = 8;
  double gamma = 0.5;
  std::string renders;
  std::string report;
  std::string align;
  std::string instance_ground_truth;
  std::string background = "0";
  bool json = false;
};

nlohmann::json AlignmentJson(const eval::SimilarityFit& fit, const std::string& poses) {
  return {{"poses", poses},
          {"pairs", fit.pairs},
          {"rms", fit.rms},
          {"scale", fit.transform.scale},
          {"rotation", fit.transform.rotation},
          {"translation", fit.transform.translation}};
}

CommandAction Setup(CLI::App& command, const GlobalOptions&) {
  auto args = std::make_shared<EvalFieldArgs>();
  command.add_option("FIELD", args->field, "Field file (field.ply written by ccgs run)")->required();
  command.add_option("--dataset", args->dataset, "Dataset folder with the held-out frames and ground truth")
      ->required();
  command.add_option("--size", args->size, "Working resolution WxH (default: native)");
  command.add_option("--test-every", args->test_every,
                     "Score every n-th frame, as the run held out (0 = every frame)")
      ->capture_default_str();
  command.add_option("--gamma", args->gamma,
                     "mIoU_3D: Gaussians farther than this (scene units) from the ground truth get no category")
      ->capture_default_str();
  command.add_option("--renders", args->renders, "Write each scored view's RGB and segmentation PNGs here");
  command.add_option("--report", args->report,
                     "Write report.html (scores, held-out renders beside ground truth, objects) and its renders/ here");
  command.add_option("--align", args->align,
                     "Dataset folder (any layout) with the poses the field was trained with, e.g. a COLMAP or "
                     "DUSt3R export: a similarity (Umeyama on the camera centres of frames of the same name) "
                     "brings the field into the ground truth's frame before mIoU_3D and Chamfer, and is reported");
  command.add_option("--instance-gt", args->instance_ground_truth,
                     "3D instance ground truth for mIoU_3D and Chamfer instead of the dataset's own: a PLY point "
                     "cloud with a vertex 'label', or a mesh with a face 'object_id' (Replica's "
                     "habitat/mesh_semantic.ply)");
  command.add_option("--background", args->background,
                     "The colour the field was trained over, behind it in the rendered views: a grey level or "
                     "R,G,B in [0, 1] (ccgs: 0 unless the optimiser's background option said otherwise; other "
                     "trainers use other colours, e.g. 1 for white)")
      ->capture_default_str();
  command.add_flag("--json", args->json, "Print the scores as JSON");
  return [args]() {
    core::Timer timer;
    CCGS_CHECK_INPUT(args->gamma > 0, "--gamma must be positive, got " << args->gamma);
    const std::array<float, 3> background = ParseBackground(args->background);
    const auto dataset =
        io::OpenDataset(DatasetOptionsOf(args->dataset, args->test_every, args->instance_ground_truth, args->size));
    const sdk::GaussianField field = scene::ReadFieldPly(args->field);
    eval::FieldEvaluationOptions eval_options;
    eval_options.miou3d.gamma = args->gamma;
    eval_options.background = background;
    std::optional<eval::SimilarityFit> alignment;
    if (!args->align.empty()) {
      io::DatasetOptions align_options;
      align_options.path = args->align;
      alignment = eval::AlignByCameraCentres(*io::OpenDataset(align_options), *dataset);
      eval_options.align_3d = alignment->transform;
    }
    const bool keep = !args->renders.empty() || !args->report.empty();
    const eval::DatasetFieldEvaluation result = eval::EvaluateFieldOnDataset(field, *dataset, eval_options, keep);
    if (!args->renders.empty()) eval::WriteEvaluationRenders(result, args->renders);
    const sdk::Figures figures = eval::FieldScoreFigures(result.scores);
    if (!args->report.empty()) {
      const fs::path dir(args->report);
      eval::WriteEvaluationRenders(result, dir / "renders");
      nlohmann::json scores = nlohmann::json::object();
      for (const auto& [name, value] : figures) scores[name] = value;
      // The report says what the figures were measured on: views the dataset holds out, or all of them.
      scores["held_out"] = dataset->FrameIndices(io::Split::kTest).empty() ? 0 : 1;
      const nlohmann::json summary = {
          {"config", args->field},
          {"dataset", dataset->path()},
          {"total_seconds", timer.Seconds()},
          {"stages", {{{"stage", "evaluate"}, {"plugin", ""}, {"seconds", timer.Seconds()},
                       {"brief", "field " + args->field + " on " + std::to_string(result.scores.views) + " views"},
                       {"figures", scores}}}}};
      report::RunReportOptions report_options;
      report_options.title = "ccgs eval field — " + fs::path(args->field).filename().string();
      report_options.field = args->field;
      const fs::path written = report::WriteReport(dir, summary, report_options);
      if (!args->json) std::printf("report: %s\n", written.string().c_str());
    }
    if (args->json) {
      nlohmann::json out;
      out["field"] = args->field;
      out["dataset"] = args->dataset;
      out["gamma"] = args->gamma;
      out["background"] = background;
      for (const auto& [name, value] : figures) out[name] = value;
      if (alignment) out["alignment"] = AlignmentJson(*alignment, args->align);
      out["seconds"] = timer.Seconds();
      std::printf("%s\n", out.dump(2).c_str());
    } else {
      std::printf("field %s on %d views of %s", args->field.c_str(), result.scores.views, args->dataset.c_str());
      if (background != std::array<float, 3>{0, 0, 0}) {
        std::printf(" (over background %.4g,%.4g,%.4g)", background[0], background[1], background[2]);
      }
      std::printf("\n");
      if (alignment) {
        const auto& t = alignment->transform;
        std::printf("  aligned by %d camera centres of %s (rms %.4g): scale %.6g, translation (%.6g, %.6g, %.6g)\n",
                    alignment->pairs, args->align.c_str(), alignment->rms, t.scale, t.translation[0],
                    t.translation[1], t.translation[2]);
      }
      for (const auto& [name, value] : figures) std::printf("  %-22s %.4f\n", name.c_str(), value);
    }
    return 0;
  };
}

}  // namespace

CCGS_REGISTER_COMMAND(eval_field, "eval field",
                      "Scores a field: PSNR/SSIM of held-out views, mIoU_s/mIoU_m, mIoU_3D, Chamfer", Setup);

}  // namespace ccgs::cli
