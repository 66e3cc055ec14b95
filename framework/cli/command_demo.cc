// `ccgs demo`: the whole method on the built-in generated room — generate, segment, pointmaps,
// associate, optimise, evaluate against the generator's ground truth, export — with progress and
// a closing summary. The scene config it runs is written beside the outputs, so
// `ccgs run OUT/scene.yaml` repeats the run.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "framework/cli/arguments.h"
#include "framework/cli/command.h"
#include "framework/cli/run_pipeline.h"
#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/interrupt.h"
#include "framework/core/progress.h"
#include "framework/core/timer.h"
#include "framework/eval/field_evaluation.h"
#include "framework/eval/mask_metrics.h"
#include "framework/run/generate_dataset.h"
#include "framework/synth/generate.h"

namespace ccgs::cli {
namespace fs = std::filesystem;
namespace {

struct DemoArgs {
  std::string out = "out/demo";
  int frames = 60;
  std::string size = "320x240";
  std::uint64_t seed = 1;
  std::string preset = "room";
  std::string segmenter = "noisy_gt";
  int test_every = 8;
  int iterations = 0;
  std::string device = "auto";
  bool json = false;
  RunOptions run;
};

std::string SceneConfigText(const DemoArgs& args, int width, int height) {
  std::ostringstream yaml;
  yaml << "# Written by `ccgs demo`; `ccgs run` on this file repeats the run.\n"
       << "dataset:\n  path: scene\n  width: " << width << "\n  height: " << height
       << "\n  test_every: " << args.test_every << "\n"
       << "output: result\n"
       << "segmenter:\n  plugin: org.ccgs.segmenter." << args.segmenter << "\n";
  if (args.segmenter == "noisy_gt") {
    // The benchmark segmenter perturbs the generator's ground-truth instance images.
    yaml << "  options:\n    gt_dir: " << fs::absolute(fs::path(args.out) / "scene").lexically_normal().string()
         << "\n    seed: " << args.seed << "\n";
  }
  yaml
       << "pointmap:\n  plugin: org.ccgs.pointmap.depth\n"
       << "associator:\n  plugin: org.ccgs.associator.pointmap\n"
       << "optimizer:\n  plugin: org.ccgs.optimizer.ccgs\n  options:\n    device: " << args.device << "\n";
  if (args.iterations > 0) yaml << "    iterations: " << args.iterations << "\n";
  yaml << "export:\n  formats: [ply, glb, cloud]\n  per_object: true\n";
  return yaml.str();
}

// mIoU_s / mIoU_m of the consistent masks against the generator's instance ground truth.
pipeline::StageRecord EvaluateMasks(const RunReport& report) {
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
pipeline::StageRecord EvaluateField(const RunReport& report) {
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
  command.add_option("--frames", args->frames, "Frames to generate")->capture_default_str()->check(CLI::Range(4, 2000));
  command.add_option("--size", args->size, "Image size WxH")->capture_default_str();
  command.add_option("--seed", args->seed, "Scene seed")->capture_default_str();
  command.add_option("--preset", args->preset, "room (smooth path) or hard (wide baseline jumps)")
      ->capture_default_str()
      ->check(CLI::IsMember({"room", "hard"}));
  command.add_option("--segmenter", args->segmenter,
                     "noisy_gt (SAM-like inconsistent masks from ground truth) or rgbd (weight-free RGB-D)")
      ->capture_default_str()
      ->check(CLI::IsMember({"noisy_gt", "rgbd"}));
  command.add_option("--test-every", args->test_every, "Hold out every n-th frame")
      ->capture_default_str()
      ->check(CLI::Range(0, 1 << 20));
  command.add_option("--iterations", args->iterations, "Optimiser iterations (0 = the plugin's default)")
      ->check(CLI::Range(0, 100000000));
  command.add_option("--device", args->device,
                     "Where the optimiser runs: cpu, cuda, cuda:N or auto (CUDA when a usable GPU is present)")->capture_default_str();
  command.add_flag("--json", args->json, "Print the summary as JSON");
  AddRunOptions(command, args->run);
  return [&global, args]() {
    core::Timer total;
    const core::InterruptScope interrupts;
    const auto [width, height] = ParseImageSize(args->size, "--size", 16, 8192);
    const fs::path out(args->out);
    core::EnsureWritableDirectory(out);

    synth::GenerateOptions generate;
    generate.frames = args->frames;
    generate.width = width;
    generate.height = height;
    generate.seed = args->seed;
    generate.preset = args->preset;
    core::Timer timer;
    core::ProgressReporter reporter(global.quiet ? core::ProgressReporter::Style::kSilent
                                                 : core::ProgressReporter::Style::kAuto);
    const synth::GenerateSummary generated = run::GenerateDataset(
        generate, out / "scene", [&](const sdk::ProgressEvent& event) { return reporter.Report(event); });
    reporter.Finish();
    const pipeline::StageRecord generate_step{
        "generate", "", timer.Seconds(),
        {std::to_string(generated.frames) + " frames, " + std::to_string(generated.objects) + " objects",
         {{"frames", double(generated.frames)}, {"objects", double(generated.objects)}}}};

    const fs::path config_path = out / "scene.yaml";
    core::WriteStreamAtomically(config_path, [&](std::ostream& s) { s << SceneConfigText(*args, width, height); }, false);
    const pipeline::SceneConfig config = pipeline::LoadSceneConfig(config_path);

    RunReport report = RunPipeline(config, global, args->run);
    report.steps.insert(report.steps.begin(), generate_step);
    report.steps.push_back(EvaluateMasks(report));
    if (report.result.has_field && !report.stopped_early) report.steps.push_back(EvaluateField(report));

    FinishRun(config, report, total.Seconds(), args->json, args->run);
    if (!args->json) {
      std::printf("outputs in %s (repeat with: ccgs run %s)\n", config.output.c_str(), config_path.string().c_str());
    }
    return 0;
  };
}

}  // namespace

CCGS_REGISTER_COMMAND(demo, "demo", "Run the whole method on the built-in generated room and evaluate it", Setup);

}  // namespace ccgs::cli
