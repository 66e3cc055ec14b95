// `ccgs run CONFIG`: runs the stages a scene config names, with progress and a closing summary.
#include <cstdio>

#include "framework/cli/command.h"
#include "framework/cli/run_pipeline.h"
#include "framework/core/interrupt.h"
#include "framework/core/timer.h"
#include "framework/pipeline/scene_config.h"

namespace ccgs::cli {
namespace {

CommandAction Setup(CLI::App& command, const GlobalOptions& global) {
  struct Args {
    std::string config;
    std::string device;
    bool json = false;
    RunOptions run;
  };
  auto args = std::make_shared<Args>();
  command.add_option("CONFIG", args->config, "Scene config file (YAML)")->required();
  command.add_option("--device", args->device,
                     "Where the optimiser runs: cpu, cuda, cuda:N or auto (CUDA when a usable GPU is present); "
                     "overrides the config's optimizer option 'device'");
  command.add_flag("--json", args->json, "Print the summary as JSON");
  AddRunOptions(command, args->run);
  return [&global, args]() {
    core::Timer total;
    const core::InterruptScope interrupts;
    pipeline::SceneConfig config = pipeline::LoadSceneConfig(args->config);
    if (!args->device.empty() && config.optimizer) config.optimizer->options["device"] = args->device;
    RunReport report = RunPipeline(config, global, args->run);
    FinishRun(config, report, total.Seconds(), args->json, args->run);
    return 0;
  };
}

}  // namespace

CCGS_REGISTER_COMMAND(run, "run", "Run the stages a scene config names and write their outputs", Setup);

}  // namespace ccgs::cli
