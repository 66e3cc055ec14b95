// `ccgs generate --out DIR`: a synthetic sequence with full ground truth in the Replica layout,
// from the built-in room or from a mesh file (--mesh).
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "framework/cli/arguments.h"
#include "framework/cli/command.h"
#include "framework/core/check.h"
#include "framework/core/interrupt.h"
#include "framework/core/progress.h"
#include "framework/run/generate_dataset.h"
#include "framework/synth/generate.h"

namespace ccgs::cli {
namespace {

struct GenerateArgs {
  std::string out;
  std::string size = "320x240";
  bool mesh_z_up = false;
  bool json = false;
};

CommandAction Setup(CLI::App& command, const GlobalOptions& global) {
  auto args = std::make_shared<GenerateArgs>();
  auto options = std::make_shared<synth::GenerateOptions>();
  command.add_option("--out", args->out, "Output folder (Replica layout plus gt_* ground-truth files)")->required();
  command.add_option("--frames", options->frames, "Number of frames")->capture_default_str()->check(CLI::Range(1, 100000));
  command.add_option("--size", args->size, "Image size WxH")->capture_default_str();
  command.add_option("--seed", options->seed, "Seed (same seed, same output)")->capture_default_str();
  command.add_option("--preset", options->preset, "room: smooth camera path; hard: wide baseline jumps")
      ->capture_default_str()
      ->check(CLI::IsMember({"room", "hard"}));
  command.add_option("--mesh", options->mesh_path, "Render this mesh scene (any format assimp reads) instead of the room, one object per node");
  command.add_flag("--mesh-z-up", args->mesh_z_up, "The mesh file is +Z up (default: +Y up, the glTF convention)");
  command.add_option("--laps", options->laps, "Turns of the camera path over the sequence")
      ->capture_default_str()
      ->check(PositiveFinite() & CLI::Range(0.0, 100.0));
  command.add_option("--gt-density", options->gt_point_density, "Ground-truth points per square metre")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
  command.add_flag("--json", args->json, "Print the summary as JSON");
  return [&global, args, options]() {
    const ImageSize size = ParseImageSize(args->size, "--size", 8, 8192);
    options->width = size.width;
    options->height = size.height;
    options->mesh_y_up = !args->mesh_z_up;
    options->Check();
    const core::InterruptScope interrupts;
    core::ProgressReporter reporter(global.quiet || args->json ? core::ProgressReporter::Style::kSilent
                                                               : core::ProgressReporter::Style::kAuto);
    const synth::GenerateSummary summary = run::GenerateDataset(
        *options, args->out, [&](const sdk::ProgressEvent& event) { return reporter.Report(event); });
    reporter.Finish();
    if (args->json) {
      const nlohmann::json j = {{"out", summary.out_dir},
                                {"frames", summary.frames},
                                {"width", options->width},
                                {"height", options->height},
                                {"objects", summary.objects},
                                {"gt_points", summary.gt_points},
                                {"seed", options->seed},
                                {"preset", options->preset},
                                {"seconds", summary.seconds}};
      std::printf("%s\n", j.dump(2).c_str());
    } else {
      std::printf("wrote %d frames (%dx%d), %d objects, %lld ground-truth points to %s in %.2f s\n", summary.frames,
                  options->width, options->height, summary.objects, static_cast<long long>(summary.gt_points),
                  summary.out_dir.c_str(), summary.seconds);
    }
    return 0;
  };
}

}  // namespace

CCGS_REGISTER_COMMAND(generate, "generate",
                      "Write a synthetic sequence with full ground truth (Replica layout) from the built-in room or a mesh",
                      Setup);

}  // namespace ccgs::cli
