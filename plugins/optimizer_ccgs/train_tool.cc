// ccgs-train: trains the field of a result folder from its stage folder (RESULT/stages, written by
// `ccgs run`) with the compute core alone — no dataset readers, plugins or exporters — so a run can
// be prepared on one machine and trained on a GPU node, then exported anywhere.
//
//   ccgs-train RESULT_DIR [--device cpu|cuda|cuda:N|auto] [--set KEY=VALUE ...] [--json] [--quiet]
//
// Uses the optimiser options the run recorded, with --set overriding any of them (the same keys and
// ranges as the scene config's optimizer options). Writes RESULT_DIR/field.ply (and its sidecar)
// atomically and RESULT_DIR/train_summary.json; held-out PSNR/SSIM are scored on the views the
// stage folder holds. Exit codes: 0 done, 1 bad input or failure (the message names the file or
// option), 2 bad command line, 130/143 interrupted (the previous field.ply stays).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <span>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/command_line.h"
#include "framework/core/device.h"
#include "framework/core/interrupt.h"
#include "framework/core/progress.h"
#include "framework/core/timer.h"
#include "framework/render/image_loss.h"
#include "framework/render/rasterizer.h"
#include "framework/scene/field_ply.h"
#include "framework/stages/stage_store.h"
#include "plugins/optimizer_ccgs/optimizer_options.h"
#include "plugins/optimizer_ccgs/trainer.h"

namespace fs = std::filesystem;
using namespace ccgs;

namespace {

constexpr const char* kUsage =
    "usage: ccgs-train RESULT_DIR [--device cpu|cuda|cuda:N|auto] [--set KEY=VALUE ...] [--json] [--quiet]\n"
    "Trains RESULT_DIR/field.ply from RESULT_DIR/stages (written by `ccgs run`), with the optimiser\n"
    "options the run recorded; --set overrides one (e.g. --set iterations=30000).\n";

struct Arguments {
  fs::path result;
  std::string device;
  std::vector<std::pair<std::string, std::string>> overrides;
  bool json = false;
  bool quiet = false;
};

// Throws core::UsageError for a bad command line.
Arguments Parse(int argc, char** argv) {
  Arguments a;
  core::CommandLine line(argc, argv);
  while (line.Next()) {
    if (line.IsHelp()) {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (line.Is("--device")) {
      a.device = line.Text();
    } else if (line.Is("--set")) {
      const std::string kv = line.Text();
      const auto eq = kv.find('=');
      if (eq == std::string::npos || eq == 0) throw core::UsageError("--set takes KEY=VALUE, got '" + kv + "'");
      a.overrides.emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
    } else if (line.Is("--json")) {
      a.json = true;
    } else if (line.Is("--quiet")) {
      a.quiet = true;
    } else if (line.IsFlag()) {
      line.Unknown();
    } else if (a.result.empty()) {
      a.result = line.argument();
    } else {
      throw core::UsageError("one result folder expected, got a second: " + line.argument());
    }
  }
  if (a.result.empty()) throw core::UsageError("no result folder given");
  return a;
}

struct HeldOutScores {
  int views = 0;
  double psnr = 0;  // mean over the views, dB
  double ssim = 0;
};

// PSNR and SSIM of the field rendered (over the training background) from each held-out view, on
// the CPU: the rasteriser and the SSIM of the training loss, so this needs nothing beyond the
// compute core.
HeldOutScores ScoreHeldOut(const sdk::GaussianField& field, std::span<const sdk::Frame> views, double background) {
  HeldOutScores s;
  render::RenderOptions ro;
  ro.background = {static_cast<float>(background), static_cast<float>(background), static_cast<float>(background)};
  render::ImageLossWorkspace workspace;
  for (const sdk::Frame& view : views) {
    const int w = view.camera.width, h = view.camera.height;
    sdk::Image<float> rendered(w, h, 3), truth(w, h, 3);
    for (std::size_t i = 0; i < truth.pixels.size(); ++i) truth.pixels[i] = view.rgb.pixels[i] / 255.0f;
    render::RenderOutputs out;
    out.color = rendered.pixels.data();
    render::ForwardState state;
    render::Forward(core::Device{}, render::RenderCamera::FromSdk(view.camera), render::ViewOf(field), ro, out, &state);
    double squared = 0;
    for (std::size_t i = 0; i < rendered.pixels.size(); ++i) {
      rendered.pixels[i] = std::clamp(rendered.pixels[i], 0.f, 1.f);
      const double d = rendered.pixels[i] - truth.pixels[i];
      squared += d * d;
    }
    const double mse = std::max(squared / rendered.pixels.size(), 1e-12);
    render::ImageLossSums sums;
    const render::ImageLossInputs in = render::ImageLossInputsOf(rendered, truth, "held-out view");
    render::ImageLoss(core::Device{}, in, 1.0f, nullptr, &sums, &workspace);
    s.psnr += -10.0 * std::log10(mse) / views.size();
    s.ssim += sums.ssim / in.count() / views.size();
    ++s.views;
  }
  return s;
}

// The recorded options with the overrides applied (a key given twice keeps the last value).
std::vector<std::pair<std::string, std::string>> Merge(std::vector<std::pair<std::string, std::string>> options,
                                                       const std::vector<std::pair<std::string, std::string>>& more) {
  for (const auto& [key, value] : more) {
    std::erase_if(options, [&](const auto& kv) { return kv.first == key; });
    options.emplace_back(key, value);
  }
  return options;
}

int Train(const Arguments& args) {
  core::Timer total;
  const fs::path stages_dir = args.result / stages::kStagesFolder;
  const stages::OptimiserInput input = stages::ReadOptimiserInput(stages_dir);
  const std::string manifest = (stages_dir / stages::kOptimiserInputManifest).string();
  CCGS_CHECK_INPUT(input.optimiser_plugin == "org.ccgs.optimizer.ccgs",
                   manifest << ": the run's optimiser is '" << input.optimiser_plugin
                            << "'; ccgs-train trains org.ccgs.optimizer.ccgs fields only");
  auto pairs = Merge(input.optimiser_options, args.overrides);
  if (!args.device.empty()) pairs = Merge(pairs, {{"device", args.device}});
  optim::OptimizerOptions options;
  try {
    options = optim::OptimizerSchema().Parse(pairs);
  } catch (const std::invalid_argument& e) {
    CCGS_CHECK_INPUT(false, "optimiser options (" << manifest << " and --set): " << e.what());
  }
  options.Check();
  const core::Device device = core::ResolveDevice(options.device);
  if (!args.quiet) {
    std::fprintf(stderr, "ccgs-train: %zu training views, %zu held-out, P^s %zu points, %d iterations on %s\n",
                 input.frames.size(), input.held_out.size(), input.cloud.size(), options.iterations,
                 device.is_cuda() ? ("cuda:" + std::to_string(device.index)).c_str() : "cpu");
  }

  core::ProgressReporter reporter(args.quiet ? core::ProgressReporter::Style::kSilent
                                             : core::ProgressReporter::Style::kAuto);
  sdk::ProgressCallback progress = [&](const sdk::ProgressEvent& e) {
    return reporter.Report(e) && core::InterruptSignal() == 0;
  };
  sdk::OptimizationInput in;
  in.frames = input.frames;
  in.masks = input.masks;
  in.cloud = &input.cloud;
  sdk::GaussianField field;
  sdk::StageSummary summary;
  core::Timer train_timer;
  optim::RunOptimization(options, in, progress, &field, &summary);
  const double train_seconds = train_timer.Seconds();
  reporter.Finish();
  core::ThrowIfInterrupted("training stopped; " + (args.result / "field.ply").string() + " is unchanged");

  const HeldOutScores scores = ScoreHeldOut(field, input.held_out, options.background);
  scene::WriteFieldPly(args.result / "field.ply", field);

  nlohmann::json s{{"tool", "ccgs-train"},
                   {"stage_fingerprint", input.fingerprint},
                   {"device", device.is_cuda() ? "cuda:" + std::to_string(device.index) : "cpu"},
                   {"iterations", options.iterations},
                   {"gaussians", field.size()},
                   {"train_seconds", train_seconds},
                   {"brief", summary.brief},
                   {"stopped_early", summary.stopped_early}};
  for (const auto& [k, v] : summary.figures) s["figures"][k] = v;
  if (scores.views > 0) s["held_out"] = {{"views", scores.views}, {"psnr", scores.psnr}, {"ssim", scores.ssim}};
  s["total_seconds"] = total.Seconds();
  core::WriteStreamAtomically(args.result / "train_summary.json", [&](std::ostream& o) { o << s.dump(2) << "\n"; },
                              false);
  if (args.json) {
    std::cout << s.dump(2) << "\n";
  } else {
    std::printf("ccgs-train: %s\n", summary.brief.c_str());
    std::printf("  field      %s (%zu Gaussians)\n", (args.result / "field.ply").c_str(), field.size());
    if (scores.views > 0) {
      std::printf("  held-out   PSNR %.2f dB, SSIM %.3f over %d views\n", scores.psnr, scores.ssim, scores.views);
    }
    std::printf("  time       %.1f s training, %.1f s in all\n", train_seconds, total.Seconds());
    std::printf("  next       ccgs export %s --out DIR (objects.json, exports and report.html of the folder "
                "describe the field the run trained)\n",
                (args.result / "field.ply").c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Arguments args;
  try {
    args = Parse(argc, argv);
  } catch (const core::UsageError& e) {
    std::fprintf(stderr, "ccgs-train: %s\n%s", e.what(), kUsage);
    return 2;
  }
  try {
    core::InterruptScope interrupts;
    return Train(args);
  } catch (const core::Interrupted& e) {
    std::fprintf(stderr, "ccgs-train: interrupted by %s: %s\n", core::SignalName(e.signal()), e.what());
    return 128 + e.signal();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ccgs-train: %s\n", e.what());
    return 1;
  }
}
