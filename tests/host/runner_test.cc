#include <gtest/gtest.h>

#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/pipeline/runner.h"

using namespace ccgs;

namespace {

// Two frames of a 32x16 scene: a left-to-right brightness ramp at 2 m depth.
std::vector<sdk::Frame> RampFrames() {
  std::vector<sdk::Frame> frames(2);
  for (int f = 0; f < 2; ++f) {
    sdk::Frame& frame = frames[f];
    frame.index = f;
    frame.name = "ramp" + std::to_string(f);
    frame.camera = {32, 16, 20.0, 20.0, 15.5, 7.5};
    frame.camera.cam_to_world[3] = 0.1 * f;  // translate along x
    frame.rgb = sdk::ImageRgb8(32, 16, 3);
    frame.depth = sdk::DepthImage(32, 16, 1, 2.0f);
    frame.depth_camera = frame.camera;
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 32; ++x)
        for (int c = 0; c < 3; ++c) frame.rgb.at(x, y)[c] = static_cast<std::uint8_t>(x * 8);
  }
  return frames;
}

pipeline::SceneConfig FullConfig() {
  pipeline::SceneConfig config;
  config.source = "test.yaml";
  config.dataset.path = "ramp";
  config.output = "out";
  config.segmenter = pipeline::StageConfig{"org.ccgs.test.segmenter", {{"levels", "4"}}, 0, {}};
  config.pointmap = pipeline::StageConfig{"org.ccgs.test.pointmap", {}, 0, {}};
  config.associator = pipeline::StageConfig{"org.ccgs.test.associator", {}, 0, {}};
  config.optimizer = pipeline::StageConfig{"org.ccgs.test.optimizer", {{"iterations", "25"}}, 0, {}};
  return config;
}

struct QuietLog {
  core::LogSink previous = core::SetLogSink([](core::LogLevel, const std::string&) {});
  ~QuietLog() { core::SetLogSink(previous); }
};

}  // namespace

TEST(PipelineRunner, RunsEveryStageInOrderThroughPlugins) {
  QuietLog quiet;
  plugin::PluginHost host;
  host.ScanFolders({CCGS_TEST_GOOD_PLUGINS});
  std::vector<std::string> steps;
  pipeline::PipelineRunner runner(host, [&](const sdk::ProgressEvent& e) {
    if (steps.empty() || steps.back() != e.step) steps.push_back(e.step);
    return true;
  });
  const auto frames = RampFrames();
  const auto result = runner.Run(FullConfig(), frames);
  EXPECT_EQ(steps, (std::vector<std::string>{"segment", "pointmap", "associate", "optimise"}));
  // The four stages, then the built-in steps of the final pass: the up axis and the cleaning.
  ASSERT_EQ(result.stages.size(), 6u);
  EXPECT_EQ(result.stages[0].stage, "segment");
  EXPECT_EQ(result.stages[3].plugin, "org.ccgs.test.optimizer");
  EXPECT_EQ(result.stages[4].stage, "up");
  EXPECT_EQ(result.stages[5].stage, "clean");
  ASSERT_TRUE(result.clean.has_value());
  ASSERT_EQ(result.masks.size(), 2u);
  // x*8 over 3 channels: bands of 8 columns; band 0 (x < 8) is "no object".
  EXPECT_EQ(result.masks[0].masks.size(), 3u);
  const std::size_t labelled = 2 * 24 * 16;
  EXPECT_EQ(result.association.cloud.size(), labelled);
  EXPECT_TRUE(result.has_field);
  EXPECT_EQ(result.field.size(), labelled);
  // The second frame is shifted by 0.1 m in x; a point of pixel (31, 0) lands at x = 0.1 + 15.5/20*2.
  EXPECT_NEAR(result.association.cloud.xyz[(labelled - 1) * 3], 0.1 + 15.5 / 20.0 * 2.0, 1e-5);
  EXPECT_EQ(result.stages[3].summary.figures[0].second, 25.0);
  EXPECT_FALSE(result.stopped_early);
  const std::string table = pipeline::FormatSummary(result.stages, 1.5);
  EXPECT_NE(table.find("org.ccgs.test.associator"), std::string::npos);
  EXPECT_NE(table.find(std::to_string(labelled) + " Gaussians"), std::string::npos);
}

TEST(PipelineRunner, ProgressCallbackCanStopEarly) {
  QuietLog quiet;
  plugin::PluginHost host;
  host.ScanFolders({CCGS_TEST_GOOD_PLUGINS});
  pipeline::PipelineRunner runner(host, [](const sdk::ProgressEvent& e) {
    return !(e.step == "optimise" && e.done >= 5);
  });
  const auto frames = RampFrames();
  const auto result = runner.Run(FullConfig(), frames);
  EXPECT_TRUE(result.stopped_early);
  ASSERT_EQ(result.stages.size(), 6u);  // a field stopped early still gets the final pass
  EXPECT_EQ(result.stages[3].summary.figures[0].second, 5.0);
  EXPECT_TRUE(result.stages[3].summary.stopped_early);
}

TEST(PipelineRunner, BadOptionFailsBeforeAnyStageRuns) {
  QuietLog quiet;
  plugin::PluginHost host;
  host.ScanFolders({CCGS_TEST_GOOD_PLUGINS});
  int events = 0;
  pipeline::PipelineRunner runner(host, [&](const sdk::ProgressEvent&) { return ++events, true; });
  auto config = FullConfig();
  config.optimizer->options["iteratoins"] = "3";
  config.optimizer->option_lines["iteratoins"] = 12;
  config.segmenter->options["levels"] = "six";
  config.segmenter->option_lines["levels"] = 5;
  config.associator->plugin = "org.ccgs.test.segmenter";
  config.associator->line = 8;
  const auto frames = RampFrames();
  try {
    runner.Run(config, frames);
    FAIL();
  } catch (const InputError& e) {
    // Every problem, each on its own line with the config's file, line and key, before anything runs.
    EXPECT_EQ(std::string(e.what()),
              "test.yaml:5: 'segmenter.options.levels' must be an integer in [2, 64], got 'six' (plugin "
              "org.ccgs.test.segmenter)\n"
              "test.yaml:8: 'associator.plugin' 'org.ccgs.test.segmenter' is a segmenter plugin (associator plugins: "
              "org.ccgs.test.associator)\n"
              "test.yaml:12: 'optimizer.options.iteratoins' is not an option of org.ccgs.test.optimizer (its options: "
              "iterations, scale, weights); did you mean 'iterations'? (plugin org.ccgs.test.optimizer)");
  }
  EXPECT_EQ(events, 0);
}

TEST(PipelineRunner, StageFailureNamesStageAndPlugin) {
  QuietLog quiet;
  plugin::PluginHost host;
  host.ScanFolders({CCGS_TEST_GOOD_PLUGINS});
  pipeline::PipelineRunner runner(host, nullptr);
  auto frames = RampFrames();
  frames[1].depth = {};
  try {
    runner.Run(FullConfig(), frames);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "pointmap stage (org.ccgs.test.pointmap) failed: ramp1: has no depth");
  }
  EXPECT_THROW(runner.Run(FullConfig(), std::span<const sdk::Frame>()), InputError);
}
