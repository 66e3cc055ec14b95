// `ccgs run CONFIG`: runs the stages a scene config names, with progress and a closing summary.
#include <cstdio>

#include "framework/cli/command.h"
#include "framework/cli/run_pipeline.h"
#include "framework/core/timer.h"
#include "framework/pipeline/scene_config.h"

namespace ccgs::cli {
namespace {

CommandAction Setup(CLI::App& command, const GlobalOptions& global) {
  struct Args {
    std::string config;
    std::string device;
    bool json = false;
  };
  auto args = std::make_shared<Args>();
  command.add_option("CONFIG", args->config, "Scene config file (YAML)")->required();
  command.add_option("--device", args->device,
                     "Where the optimiser runs: cpu, cuda, cuda:N or auto (CUDA when a usable GPU is present); "
                     "overrides the config's optimizer option 'device'");
  command.add_flag("--json", args->json, "Print the summary as JSON");
  return [&global, args]() {
    core::Timer total;
    pipeline::SceneConfig config = pipeline::LoadSceneConfig(args->config);
    if (!args->device.empty() && config.optimizer) config.optimizer->options["device"] = args->device;
    const RunReport report = RunPipeline(config, global);
    FinishRun(config, report, total.Seconds(), args->json);
    return 0;
  };
}

}  // namespace

CCGS_REGISTER_COMMAND(run, "run", "Run the stages a scene config names and write their outputs", Setup);

}  // namespace ccgs::cli
