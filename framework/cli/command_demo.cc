// `ccgs demo`: the whole method on the built-in generated room — generate, segment, pointmaps,
// associate, optimise, evaluate against the generator's ground truth, export — with progress and
// a closing summary. The controller is run::RunDemo (framework/run/demo.h); this command parses
// its flags, scores the run with eval/ (masks and field against the generator's ground truth) and
// prints.
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "framework/cli/arguments.h"
#include "framework/cli/command.h"
#include "framework/cli/plugin_loading.h"
#include "framework/cli/run_pipeline.h"
#include "framework/core/check.h"
#include "framework/core/interrupt.h"
#include "framework/core/timer.h"
#include "framework/eval/field_evaluation.h"
#include "framework/eval/mask_metrics.h"
#include "framework/run/demo.h"

namespace ccgs::cli {
namespace fs = std::filesystem;
namespace {

struct DemoArgs {
  std::string out = "out/demo";
  std::string size = "320x240";
  run::DemoOptions demo;
  bool json = false;
};

// mIoU_s / mIoU_m of the consistent masks against the generator's instance ground truth.
pipeline::StageRecord EvaluateMasks(const run::RunState& report) {
  core::Timer timer;
  eval::MaskMetricAccumulator accumulator;
  const auto train = report.dataset->FrameIndices(io::Split::kTrain);
  const auto& masks = report.result.association.masks;
  for (std::size_t i = 0; i < masks.size() && i < train.size(); ++i) {
    accumulator.AddView(masks[i].labels, report.dataset->LoadInstanceMasks(train[i]).labels);
  }
  const eval::MaskScores scores = accumulator.Finish();
  // Walls, floor and ceiling should each come out as one id; a piece is an id lying mostly on the
  // surface with at least eval::kPieceShare of its pixels.
  const eval::SurfacePieces surfaces = eval::CountSurfacePieces(
      scores, report.dataset->HasObjects() ? eval::StructureObjects(report.dataset->LoadObjects())
                                           : std::vector<sdk::label_t>{});
  char brief[240];
  std::snprintf(brief, sizeof brief,
                "masks: mIoU_s %.1f, mIoU_m %.1f (%d objects found, %d in ground truth); walls, floor and "
                "ceiling: %d of %d in one id",
                100 * scores.miou_s, 100 * scores.miou_m, scores.pred_objects, scores.gt_objects, surfaces.in_one_id,
                surfaces.surfaces);
  if (surfaces.in_one_id < surfaces.surfaces) {
    const std::size_t used = std::strlen(brief);
    std::snprintf(brief + used, sizeof brief - used, " (the most split in %d pieces)", surfaces.most_pieces);
  }
  return {"evaluate", "", timer.Seconds(),
          {brief,
           {{"miou_s", 100 * scores.miou_s},
            {"miou_m", 100 * scores.miou_m},
            {"pred_objects", double(scores.pred_objects)},
            {"gt_objects", double(scores.gt_objects)},
            {"surfaces", double(surfaces.surfaces)},
            {"surfaces_in_one_id", double(surfaces.in_one_id)},
            {"surface_most_pieces", double(surfaces.most_pieces)}}}};
}

// PSNR/SSIM of the held-out views, rendered segmentation, mIoU_3D and Chamfer against the
// generator's labelled point cloud; the held-out renders go to result/renders/ for people to look at.
pipeline::StageRecord EvaluateField(const run::RunState& report) {
  core::Timer timer;
  const eval::DatasetFieldEvaluation evaluation =
      eval::EvaluateFieldOnDataset(report.result.field, *report.dataset, {}, /*keep_renders=*/true);
  eval::WriteEvaluationRenders(evaluation, report.staging() / "renders");
  const eval::FieldScores& s = evaluation.scores;
  char brief[200];
  std::snprintf(brief, sizeof brief, "field: PSNR %.2f dB, SSIM %.3f on %d held-out views; mIoU_3D %.1f, Chamfer %.4f",
                s.psnr, s.ssim, s.views, 100 * s.miou_3d, s.chamfer.chamfer);
  sdk::Figures figures = eval::FieldScoreFigures(s);
  figures.push_back({"held_out", report.dataset->FrameIndices(io::Split::kTest).empty() ? 0.0 : 1.0});
  return {"evaluate", "", timer.Seconds(), {brief, figures}};
}

CommandAction Setup(CLI::App& command, const GlobalOptions& global) {
  auto args = std::make_shared<DemoArgs>();
  command.add_option("--out", args->out, "Output folder (scene/, result/, scene.yaml)")->capture_default_str();
  command.add_option("--frames", args->demo.scene.frames, "Frames to generate")
      ->capture_default_str()
      ->check(CLI::Range(4, 2000));
  command.add_option("--size", args->size, "Image size WxH")->capture_default_str();
  command.add_option("--seed", args->demo.scene.seed, "Scene seed")->capture_default_str();
  command.add_option("--preset", args->demo.scene.preset, "room (smooth path) or hard (wide baseline jumps)")
      ->capture_default_str()
      ->check(CLI::IsMember({"room", "hard"}));
  command.add_option("--segmenter", args->demo.segmenter,
                     "noisy_gt (SAM-like inconsistent masks from ground truth) or rgbd (weight-free RGB-D)")
      ->capture_default_str()
      ->check(CLI::IsMember({"noisy_gt", "rgbd"}));
  command.add_option("--test-every", args->demo.test_every, "Hold out every n-th frame")
      ->capture_default_str()
      ->check(CLI::Range(0, 1 << 20));
  command.add_option("--iterations", args->demo.iterations, "Optimiser iterations (0 = the plugin's default)")
      ->check(CLI::Range(0, 100000000));
  command.add_option("--device", args->demo.device,
                     "Where the optimiser runs: cpu, cuda, cuda:N or auto (CUDA when a usable GPU is present)")
      ->capture_default_str();
  command.add_flag("--json", args->json, "Print the summary as JSON");
  AddRunOptions(command, args->demo.run);
  return [&global, args]() {
    const core::InterruptScope interrupts;
    run::DemoOptions options = args->demo;
    const ImageSize size = ParseImageSize(args->size, "--size", 16, 8192);
    options.scene.width = size.width;
    options.scene.height = size.height;
    options.out = args->out;
    const auto host = LoadPlugins(global);
    ToolProgress progress(global);
    const auto evaluate = [&](run::RunState& state) {
      progress.Finish();
      std::vector<pipeline::StageRecord> steps{EvaluateMasks(state)};
      if (state.result.has_field && !state.stopped_early) steps.push_back(EvaluateField(state));
      return steps;
    };
    const run::DemoSummary demo = run::RunDemo(options, *host, progress.Callback(), evaluate);
    PrintSummary(demo.run, args->json);
    if (!args->json) {
      std::printf("outputs in %s (repeat with: ccgs run %s)\n", demo.run.output.string().c_str(),
                  demo.config.string().c_str());
    }
    return 0;
  };
}

}  // namespace

CCGS_REGISTER_COMMAND(demo, "demo", "Run the whole method on the built-in generated room and evaluate it", Setup);

}  // namespace ccgs::cli
