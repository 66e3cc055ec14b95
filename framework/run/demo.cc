#include "framework/run/demo.h"

#include <sstream>

#include "framework/core/atomic_file.h"
#include "framework/core/timer.h"
#include "framework/pipeline/scene_config.h"
#include "framework/run/generate_dataset.h"

namespace ccgs::run {
namespace fs = std::filesystem;

std::string DemoSceneConfig(const DemoOptions& options) {
  std::ostringstream yaml;
  yaml << "# Written by `ccgs demo`; `ccgs run` on this file repeats the run.\n"
       << "dataset:\n  path: scene\n  width: " << options.scene.width << "\n  height: " << options.scene.height
       << "\n  test_every: " << options.test_every << "\n"
       << "output: result\n"
       << "segmenter:\n  plugin: org.ccgs.segmenter." << options.segmenter << "\n";
  if (options.segmenter == "noisy_gt") {
    // The benchmark segmenter perturbs the generator's ground-truth instance images.
    yaml << "  options:\n    gt_dir: " << fs::absolute(options.out / "scene").lexically_normal().string()
         << "\n    seed: " << options.scene.seed << "\n";
  }
  yaml << "pointmap:\n  plugin: org.ccgs.pointmap.depth\n"
       << "associator:\n  plugin: org.ccgs.associator.pointmap\n"
       << "optimizer:\n  plugin: org.ccgs.optimizer.ccgs\n  options:\n    device: " << options.device << "\n";
  if (options.iterations > 0) yaml << "    iterations: " << options.iterations << "\n";
  yaml << "export:\n  formats: [ply, glb, cloud]\n  per_object: true\n";
  return yaml.str();
}

DemoSummary RunDemo(const DemoOptions& options, const plugin::PluginHost& host, const sdk::ProgressCallback& progress,
                    const RunEvaluation& evaluate) {
  core::Timer total;
  core::EnsureWritableDirectory(options.out);
  core::Timer timer;
  const synth::GenerateSummary generated = GenerateDataset(options.scene, options.out / "scene", progress);
  const pipeline::StageRecord generate_step{
      "generate", "", timer.Seconds(),
      {std::to_string(generated.frames) + " frames, " + std::to_string(generated.objects) + " objects",
       {{"frames", double(generated.frames)}, {"objects", double(generated.objects)}}}};

  DemoSummary demo;
  demo.config = options.out / "scene.yaml";
  core::WriteStreamAtomically(demo.config, [&](std::ostream& s) { s << DemoSceneConfig(options); }, false);
  const pipeline::SceneConfig config = pipeline::LoadSceneConfig(demo.config);
  RunState state = StartRun(config, host, progress, options.run);
  state.steps.insert(state.steps.begin(), generate_step);
  if (evaluate) {
    for (pipeline::StageRecord& step : evaluate(state)) state.steps.push_back(std::move(step));
  }
  demo.run = FinishRun(config, state, total.Seconds(), options.run);
  return demo;
}

}  // namespace ccgs::run
