// The demo as a controller, for `ccgs demo` and host applications: generate the built-in room
// (run::GenerateDataset), write the scene config that runs the whole method on it beside it
// (OUT/scene.yaml: `ccgs run OUT/scene.yaml` repeats the run), run it as one transaction
// (run::StartRun / FinishRun) into OUT/result, with the caller's evaluation added as steps of the
// run's summary before the commit.
//
//   run::DemoOptions options;                      // 60 frames at 320x240 by default
//   const run::DemoSummary demo = run::RunDemo(options, host, progress, evaluate);
//   // demo.run.output is OUT/result; demo.config is OUT/scene.yaml
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "ccgs/sdk/sdk.h"
#include "framework/pipeline/runner.h"
#include "framework/plugin/plugin_host.h"
#include "framework/run/run.h"
#include "framework/synth/generate.h"

namespace ccgs::run {

struct DemoOptions {
  std::filesystem::path out = "out/demo";  // scene/, result/, scene.yaml
  synth::GenerateOptions scene;            // frames, size, seed, preset of the generated room
  std::string segmenter = "noisy_gt";      // noisy_gt (SAM-like masks from ground truth) or rgbd
  int test_every = 8;                      // hold out every n-th frame
  int iterations = 0;                      // optimiser iterations (0: the plugin's default)
  std::string device = "auto";             // where the optimiser runs
  RunOptions run;
};

// Scores a run before its commit (it may add files to state.staging()): the steps it returns go
// into the run's summary and report after the stages.
using RunEvaluation = std::function<std::vector<pipeline::StageRecord>(RunState& state)>;

struct DemoSummary {
  RunSummary run;                  // the committed result folder and its summary
  std::filesystem::path config;    // OUT/scene.yaml
};

// The scene config RunDemo writes (YAML), for a room of width x height.
std::string DemoSceneConfig(const DemoOptions& options);

// Generates, runs and commits; `progress` sees the generation and every stage (false stops the
// current step). Throws as GenerateDataset and StartRun do (inside a core::InterruptScope a
// signal throws core::Interrupted; the previous outputs stay).
DemoSummary RunDemo(const DemoOptions& options, const plugin::PluginHost& host, const sdk::ProgressCallback& progress,
                    const RunEvaluation& evaluate = {});

}  // namespace ccgs::run
