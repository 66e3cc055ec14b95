#include <gtest/gtest.h>

#include <cstring>
#include <tuple>

#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/pipeline/runner.h"

using namespace ccgs;

namespace {

// Frames of a 32x16 scene (two unless asked): a left-to-right brightness ramp at 2 m depth.
std::vector<sdk::Frame> RampFrames(int count = 2) {
  std::vector<sdk::Frame> frames(count);
  for (int f = 0; f < count; ++f) {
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

// `undistort_masks: true`: the host resamples the segmenter's masks of the images as stored into
// the frames (here a shift by 16 columns stands in for the undistortion) and counts each mask's area
// again, dropping masks no pixel keeps; without the key the masks are taken as they come. The
// test segmenter's masks are bands of 8 columns (x 8..15, 16..23, 24..31; x < 8 is no object).
TEST(PipelineRunner, MasksOfTheStoredImagesAreResampledIntoTheFrames) {
  QuietLog quiet;
  plugin::PluginHost host;
  host.ScanFolders({CCGS_TEST_GOOD_PLUGINS});
  pipeline::PipelineRunner runner(host, {});
  pipeline::SceneConfig config = FullConfig();
  config.pointmap.reset();
  config.associator.reset();
  config.optimizer.reset();
  pipeline::RunControl control;
  int calls = 0;
  control.labels_of_stored_image = [&calls](const sdk::Frame& frame, const sdk::LabelImage& labels) {
    ++calls;
    EXPECT_EQ(labels.width, frame.camera.width);
    sdk::LabelImage shifted(labels.width, labels.height, 1);
    for (int y = 0; y < labels.height; ++y) {
      for (int x = 0; x + 16 < labels.width; ++x) shifted.at(x, y)[0] = labels.at(x + 16, y)[0];
    }
    return shifted;
  };
  const auto frames = RampFrames();
  const auto as_given = runner.Run(config, frames, control);
  EXPECT_EQ(calls, 0);
  ASSERT_EQ(as_given.masks[0].masks.size(), 3u);

  config.segmenter->undistort_masks = true;
  const auto resampled = runner.Run(config, frames, control);
  EXPECT_EQ(calls, 2);
  ASSERT_EQ(resampled.masks.size(), 2u);
  const sdk::MaskSet& masks = resampled.masks[0];
  // The band of x 8..15 moved out of the image; the two others moved left by 16 columns.
  ASSERT_EQ(masks.masks.size(), 2u);
  EXPECT_EQ(masks.masks[0].id, as_given.masks[0].masks[1].id);
  EXPECT_EQ(masks.masks[1].id, as_given.masks[0].masks[2].id);
  EXPECT_EQ(masks.masks[0].area, 8 * 16);
  EXPECT_EQ(masks.masks[1].area, 8 * 16);
  EXPECT_EQ(masks.labels.at(3, 3)[0], masks.masks[0].id);
  EXPECT_EQ(masks.labels.at(8, 3)[0], masks.masks[1].id);
  EXPECT_EQ(masks.labels.at(30, 3)[0], sdk::kNoObject);
  EXPECT_NE(resampled.stages[0].summary.brief.find("undistorted with the frames"), std::string::npos);
}

namespace {

// Every configured stage with `isolate: true`.
pipeline::SceneConfig Isolated(pipeline::SceneConfig config) {
  for (auto* stage : {&config.segmenter, &config.pointmap, &config.associator, &config.optimizer}) {
    if (*stage) (*stage)->isolate = true;
  }
  return config;
}

}  // namespace

// In process and in an isolated stage's child alike, a stop request from the progress callback
// reaches the stage.
TEST(PipelineRunner, ProgressCallbackCanStopEarly) {
  QuietLog quiet;
  plugin::PluginHost host;
  host.ScanFolders({CCGS_TEST_GOOD_PLUGINS});
  pipeline::PipelineRunner runner(host, [](const sdk::ProgressEvent& e) {
    return !(e.step == "optimise" && e.done >= 5);
  });
  const auto frames = RampFrames();
  for (const bool isolate : {false, true}) {
    SCOPED_TRACE(isolate ? "isolated" : "in process");
    const auto result = runner.Run(isolate ? Isolated(FullConfig()) : FullConfig(), frames);
    EXPECT_TRUE(result.stopped_early);
    ASSERT_EQ(result.stages.size(), 6u);  // a field stopped early still gets the final pass
    EXPECT_EQ(result.stages[3].summary.figures[0].second, 5.0);
    EXPECT_TRUE(result.stages[3].summary.stopped_early);
    EXPECT_TRUE(result.has_field);
  }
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

// In process and from an isolated stage's child alike: the same error type and message.
TEST(PipelineRunner, StageFailureNamesStageAndPlugin) {
  QuietLog quiet;
  plugin::PluginHost host;
  host.ScanFolders({CCGS_TEST_GOOD_PLUGINS});
  pipeline::PipelineRunner runner(host, nullptr);
  auto frames = RampFrames();
  frames[1].depth = {};
  for (const bool isolate : {false, true}) {
    SCOPED_TRACE(isolate ? "isolated" : "in process");
    try {
      runner.Run(isolate ? Isolated(FullConfig()) : FullConfig(), frames);
      FAIL();
    } catch (const InputError& e) {
      FAIL() << "came back as bad input: " << e.what();
    } catch (const Error& e) {
      EXPECT_STREQ(e.what(), "pointmap stage (org.ccgs.test.pointmap) failed: ramp1: has no depth");
    }
  }
  EXPECT_THROW(runner.Run(FullConfig(), std::span<const sdk::Frame>()), InputError);
}

namespace {

template <typename T>
bool SameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

void ExpectSameMasks(const std::vector<sdk::MaskSet>& a, const std::vector<sdk::MaskSet>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].frame, b[i].frame);
    EXPECT_EQ(a[i].labels.width, b[i].labels.width);
    EXPECT_EQ(a[i].labels.height, b[i].labels.height);
    EXPECT_EQ(a[i].labels.pixels, b[i].labels.pixels);
    ASSERT_EQ(a[i].masks.size(), b[i].masks.size());
    for (std::size_t m = 0; m < a[i].masks.size(); ++m) {
      EXPECT_EQ(std::tie(a[i].masks[m].id, a[i].masks[m].score, a[i].masks[m].area),
                std::tie(b[i].masks[m].id, b[i].masks[m].score, b[i].masks[m].area));
    }
  }
}

using Events = std::vector<std::tuple<std::string, std::int64_t, std::int64_t, sdk::Figures>>;

}  // namespace

// A plugin that crashes in its isolated process is an error naming the stage, the plugin and the
// signal; the host (this test) lives on and runs the next config.
TEST(PipelineRunner, AnIsolatedStageThatCrashesIsAnErrorAndTheHostLivesOn) {
  QuietLog quiet;
  plugin::PluginHost host;
  host.ScanFolders({CCGS_TEST_GOOD_PLUGINS, CCGS_TEST_CRASHING_PLUGINS});
  std::vector<std::int64_t> done;
  pipeline::PipelineRunner runner(host, [&](const sdk::ProgressEvent& e) { return done.push_back(e.done), true; });
  auto config = FullConfig();
  config.segmenter = pipeline::StageConfig{"org.ccgs.test.crashing", {}, 3, {}, true};
  const auto frames = RampFrames(4);
  try {
    runner.Run(config, frames);
    FAIL() << "the crash was not reported";
  } catch (const InputError& e) {
    FAIL() << "a crash reported as bad input: " << e.what();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "segment stage (org.ccgs.test.crashing) crashed (SIGSEGV) in its isolated process");
  }
  EXPECT_EQ(done, (std::vector<std::int64_t>{1, 2}));  // frames 0 and 1 were segmented first
  done.clear();
  const auto result = runner.Run(FullConfig(), frames);
  EXPECT_EQ(result.masks.size(), 4u);
  EXPECT_EQ(result.field.size(), 4u * 24 * 16);
}

// Isolated, every stage gives exactly what it gives in-process, with the same progress events.
TEST(PipelineRunner, IsolatedStagesGiveExactlyTheInProcessResults) {
  QuietLog quiet;
  plugin::PluginHost host;
  host.ScanFolders({CCGS_TEST_GOOD_PLUGINS});
  Events events;
  pipeline::PipelineRunner runner(host, [&](const sdk::ProgressEvent& e) {
    events.emplace_back(e.step, e.done, e.total, e.figures);
    return true;
  });
  auto config = FullConfig();
  config.optimizer->options["weights"] = plugin::OptionValue::List({"0.5", "2"});
  const auto frames = RampFrames(3);
  const auto here = runner.Run(config, frames);
  const Events here_events = events;
  events.clear();
  const auto apart = runner.Run(Isolated(config), frames);

  EXPECT_EQ(events, here_events);
  EXPECT_EQ(here_events.size(), 3u + 3u + 3u + 25u);
  ExpectSameMasks(apart.masks, here.masks);
  EXPECT_EQ(apart.masks[2].masks.size(), 3u);
  ASSERT_EQ(apart.pointmaps.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(apart.pointmaps[i].frame, here.pointmaps[i].frame);
    EXPECT_EQ(apart.pointmaps[i].width, here.pointmaps[i].width);
    EXPECT_EQ(apart.pointmaps[i].height, here.pointmaps[i].height);
    EXPECT_TRUE(SameBits(apart.pointmaps[i].xyz, here.pointmaps[i].xyz));
    EXPECT_TRUE(SameBits(apart.pointmaps[i].confidence, here.pointmaps[i].confidence));
  }
  ExpectSameMasks(apart.association.masks, here.association.masks);
  EXPECT_TRUE(SameBits(apart.association.cloud.xyz, here.association.cloud.xyz));
  EXPECT_EQ(apart.association.cloud.rgb, here.association.cloud.rgb);
  EXPECT_EQ(apart.association.cloud.labels, here.association.cloud.labels);
  EXPECT_EQ(apart.association.cloud.size(), 3u * 24 * 16);
  EXPECT_EQ(apart.association.summary.brief, here.association.summary.brief);
  EXPECT_EQ(apart.association.summary.figures, here.association.summary.figures);
  const sdk::GaussianField& a = apart.field;
  const sdk::GaussianField& b = here.field;
  EXPECT_EQ(a.sh_degree, b.sh_degree);
  EXPECT_EQ(a.identity_dim, b.identity_dim);
  EXPECT_TRUE(SameBits(a.means, b.means));
  EXPECT_TRUE(SameBits(a.log_scales, b.log_scales));
  EXPECT_TRUE(SameBits(a.rotations, b.rotations));
  EXPECT_TRUE(SameBits(a.opacity_logits, b.opacity_logits));
  EXPECT_TRUE(SameBits(a.sh, b.sh));
  EXPECT_TRUE(SameBits(a.identity, b.identity));
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_TRUE(SameBits(a.classifier_weights, b.classifier_weights));
  EXPECT_TRUE(SameBits(a.classifier_bias, b.classifier_bias));
  EXPECT_EQ(a.class_labels, b.class_labels);
  EXPECT_EQ(a.size(), 3u * 24 * 16);
  ASSERT_EQ(apart.stages.size(), here.stages.size());
  for (std::size_t i = 0; i < here.stages.size(); ++i) {
    EXPECT_EQ(apart.stages[i].stage, here.stages[i].stage);
    EXPECT_EQ(apart.stages[i].plugin, here.stages[i].plugin);
    EXPECT_EQ(apart.stages[i].summary.brief, here.stages[i].summary.brief);
    EXPECT_EQ(apart.stages[i].summary.figures, here.stages[i].summary.figures);
    EXPECT_EQ(apart.stages[i].summary.stopped_early, here.stages[i].summary.stopped_early);
  }
  // The optimiser's summary came back whole: its figures include the list option's values.
  EXPECT_EQ(apart.stages[3].summary.figures,
            (sdk::Figures{{"iterations", 25}, {"gaussians", 3 * 24 * 16}, {"weight_0", 0.5}, {"weight_1", 2}}));
  EXPECT_EQ(apart.has_field, here.has_field);
  EXPECT_FALSE(apart.stopped_early);
}

TEST(PipelineRunner, AStopRequestInAnIsolatedSegmenterKeepsTheMasksSoFar) {
  QuietLog quiet;
  plugin::PluginHost host;
  host.ScanFolders({CCGS_TEST_GOOD_PLUGINS});
  // Stopped in the segmenter's loop: the mask sets segmented so far come back, and nothing runs after.
  pipeline::PipelineRunner early(host, [](const sdk::ProgressEvent& e) { return !(e.step == "segment" && e.done == 2); });
  const auto segmented = early.Run(Isolated(FullConfig()), RampFrames(4));
  EXPECT_TRUE(segmented.stopped_early);
  ASSERT_EQ(segmented.masks.size(), 2u);
  EXPECT_EQ(segmented.masks[1].frame, 1);
  EXPECT_TRUE(segmented.pointmaps.empty());
  EXPECT_FALSE(segmented.has_field);
}

TEST(PipelineRunner, ChecksOnWhatAnIsolatedStageHandsBackAreInputErrors) {
  QuietLog quiet;
  plugin::PluginHost host;
  host.ScanFolders({CCGS_TEST_GOOD_PLUGINS});
  pipeline::PipelineRunner runner(host, nullptr);
  auto frames = RampFrames();
  // A check on what came back from the child: every depth reading is missing, an input error.
  for (auto& f : frames) f.depth = sdk::DepthImage(32, 16, 1, 0.0f);
  try {
    runner.Run(Isolated(FullConfig()), frames);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pointmap stage (org.ccgs.test.pointmap) found no valid 3D point in any of "
                                         "the 2 frames"),
              std::string::npos)
        << e.what();
  }
}
