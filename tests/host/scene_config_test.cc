#include <gtest/gtest.h>

#include "framework/core/check.h"
#include "framework/pipeline/scene_config.h"

using namespace ccgs;
using pipeline::ParseSceneConfig;

namespace {
std::string ErrorOf(const std::string& text) {
  try {
    ParseSceneConfig(text, "scene.yaml", "/base");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(SceneConfig, ParsesEveryStageAndResolvesPaths) {
  const auto config = ParseSceneConfig(R"(
dataset:
  path: data/room
  stride: 2
  max_frames: 40
  width: 320
  height: 240
  test_every: 8
  instance_ground_truth: replica/room_0/habitat/mesh_semantic.ply
output: out/room
segmenter:
  plugin: org.ccgs.segmenter.rgbd
  options:
    min_region: 200
    weights: [1, 2.5]
pointmap: {plugin: org.ccgs.pointmap.depth}
associator:
  plugin: org.ccgs.associator.pointmap
optimizer:
  plugin: org.ccgs.optimizer.ccgs
  options: {iterations: 3000, plane: off}
export:
  formats: [ply, glb]
  per_object: true
)",
                                       "scene.yaml", "/base");
  EXPECT_EQ(config.dataset.path, "/base/data/room");
  EXPECT_EQ(config.dataset.stride, 2);
  EXPECT_EQ(config.dataset.max_frames, 40);
  EXPECT_EQ(config.dataset.width, 320);
  EXPECT_EQ(config.dataset.height, 240);
  EXPECT_EQ(config.dataset.test_every, 8);
  EXPECT_EQ(config.dataset.instance_ground_truth, "/base/replica/room_0/habitat/mesh_semantic.ply");
  EXPECT_EQ(config.output, "/base/out/room");
  ASSERT_TRUE(config.segmenter);
  EXPECT_EQ(config.segmenter->plugin, "org.ccgs.segmenter.rgbd");
  EXPECT_EQ(config.segmenter->options.at("min_region"), plugin::OptionValue("200"));
  // A list keeps its elements apart (each reaches the plugin as its own value).
  EXPECT_EQ(config.segmenter->options.at("weights"), plugin::OptionValue::List({"1", "2.5"}));
  EXPECT_EQ(config.pointmap->plugin, "org.ccgs.pointmap.depth");
  EXPECT_EQ(config.optimizer->options.at("plane"), plugin::OptionValue("off"));
  ASSERT_TRUE(config.exports);
  EXPECT_EQ(config.exports->formats, (std::vector<std::string>{"ply", "glb"}));
  EXPECT_TRUE(config.exports->per_object);
}

TEST(SceneConfig, AbsolutePathsAndShortDatasetForm) {
  const auto config = ParseSceneConfig("dataset: /data/seq\noutput: /tmp/out\n", "s.yaml", "/base");
  EXPECT_EQ(config.dataset.path, "/data/seq");
  EXPECT_EQ(config.output, "/tmp/out");
  EXPECT_FALSE(config.segmenter);
}

TEST(SceneConfig, UpAxisAndCleaning) {
  auto config = ParseSceneConfig("dataset: d\noutput: o\n", "s.yaml", "/base");
  EXPECT_FALSE(config.up);  // estimated by the run
  EXPECT_TRUE(config.clean);
  config = ParseSceneConfig("dataset: d\noutput: o\nup: +z\nclean: false\n", "s.yaml", "/base");
  ASSERT_TRUE(config.up);
  EXPECT_EQ(*config.up, (scene::Vec3d{0, 0, 1}));
  EXPECT_FALSE(config.clean);
  EXPECT_FALSE(ParseSceneConfig("dataset: d\noutput: o\nup: auto\n", "s.yaml", "/base").up);
  EXPECT_EQ(ErrorOf("dataset: d\noutput: o\nup: sideways\n"),
            "scene.yaml:3: 'up' must be +x, -x, +y, -y, +z, -z, three components x,y,z or auto, got 'sideways'");
}

TEST(SceneConfig, IsolateIsABooleanPerStage) {
  const auto config = ParseSceneConfig(
      "dataset: d\noutput: o\nsegmenter: {plugin: s, isolate: true}\npointmap: {plugin: p, isolate: false}\n"
      "associator:\n  plugin: a\n  isolate: yes\noptimizer: {plugin: g}\n",
      "s.yaml", "/base");
  ASSERT_TRUE(config.segmenter && config.pointmap && config.associator && config.optimizer);
  EXPECT_TRUE(config.segmenter->isolate);
  EXPECT_FALSE(config.pointmap->isolate);
  EXPECT_TRUE(config.associator->isolate);
  EXPECT_FALSE(config.optimizer->isolate);  // in-process unless asked
  EXPECT_EQ(ErrorOf("dataset: d\noutput: o\nsegmenter:\n  plugin: x\n  isolate: maybe\n"),
            "scene.yaml:5: 'segmenter.isolate' must be true or false, got 'maybe'");
  EXPECT_EQ(ErrorOf("dataset: d\noutput: o\nsegmenter: {plugin: x}\nassociator: {plugin: y, isolate: [true]}\n"),
            "scene.yaml:4: 'associator.isolate' must be a single value");
}

// Only a segmenter's masks can be of the images as stored.
TEST(SceneConfig, UndistortMasksIsABooleanOfTheSegmenterStage) {
  const auto config = ParseSceneConfig("dataset: d\noutput: o\nsegmenter: {plugin: s, undistort_masks: true}\n",
                                       "s.yaml", "/base");
  ASSERT_TRUE(config.segmenter);
  EXPECT_TRUE(config.segmenter->undistort_masks);
  EXPECT_FALSE(ParseSceneConfig("dataset: d\noutput: o\nsegmenter: {plugin: s}\n", "s.yaml", "/base")
                   .segmenter->undistort_masks);
  EXPECT_EQ(ErrorOf("dataset: d\noutput: o\nsegmenter:\n  plugin: x\n  undistort_masks: sometimes\n"),
            "scene.yaml:5: 'segmenter.undistort_masks' must be true or false, got 'sometimes'");
  EXPECT_EQ(ErrorOf("dataset: d\noutput: o\noptimizer:\n  plugin: x\n  undistort_masks: true\n"),
            "scene.yaml:5: 'optimizer.undistort_masks' is not a known key (expected one of: isolate, options, plugin)");
}

TEST(SceneConfig, UnknownKeysAreErrorsNamingKeyAndLine) {
  EXPECT_EQ(ErrorOf("dataset: d\noutput: o\nsegmenter:\n  plugin: x\n  optoins: {a: 1}\n"),
            "scene.yaml:5: 'segmenter.optoins' is not a known key (expected one of: isolate, options, plugin, "
            "undistort_masks); did you mean 'options'?");
  EXPECT_EQ(ErrorOf("dataset: d\noutput: o\nsegmenter:\n  plugin: x\n  isolated: true\n"),
            "scene.yaml:5: 'segmenter.isolated' is not a known key (expected one of: isolate, options, plugin, "
            "undistort_masks); did you mean 'isolate'?");
  EXPECT_EQ(ErrorOf("dataset: {path: d, strid: 2}\noutput: o\n"),
            "scene.yaml:1: 'dataset.strid' is not a known key (expected one of: height, instance_ground_truth, "
            "max_frames, path, stride, test_every, width); did you mean 'stride'?");
  EXPECT_NE(ErrorOf("datset: d\noutput: o\n").find("'datset' is not a known key"), std::string::npos);
}

TEST(SceneConfig, WrongTypesAndRangesNameTheKey) {
  EXPECT_EQ(ErrorOf("dataset: {path: d, stride: two}\noutput: o\n"),
            "scene.yaml:1: 'dataset.stride' must be an integer, got 'two'");
  EXPECT_EQ(ErrorOf("dataset: {path: d, stride: 0}\noutput: o\n"),
            "scene.yaml:1: 'dataset.stride' must be between 1 and 1048576, got 0");
  EXPECT_EQ(ErrorOf("dataset: d\noutput: [a, b]\n"), "scene.yaml:2: 'output' must be a single value");
  EXPECT_NE(ErrorOf("dataset: d\noutput: o\nexport: {formats: [ply], per_object: maybe}\noptimizer: {plugin: x}\n"
                    "associator: {plugin: y}\nsegmenter: {plugin: z}\n")
                .find("'export.per_object' must be true or false, got 'maybe'"),
            std::string::npos);
  EXPECT_NE(ErrorOf("dataset: d\noutput: o\nsegmenter: {options: {a: 1}}\n").find("'segmenter' needs a 'plugin' id"),
            std::string::npos);
}

TEST(SceneConfig, MissingSectionsAndStageOrder) {
  EXPECT_NE(ErrorOf("output: o\n").find("'dataset' is required"), std::string::npos);
  EXPECT_NE(ErrorOf("dataset: d\n").find("'output' is required"), std::string::npos);
  EXPECT_NE(ErrorOf("").find("the config is empty"), std::string::npos);
  EXPECT_NE(ErrorOf("dataset: [unclosed\n").find("not valid YAML"), std::string::npos);
  EXPECT_EQ(ErrorOf("dataset: d\noutput: o\nassociator: {plugin: a}\n"),
            "scene.yaml: 'associator' needs masks: configure a 'segmenter' stage");
  EXPECT_EQ(ErrorOf("dataset: {path: d, width: 10}\noutput: o\n"),
            "scene.yaml: 'dataset.width' and 'dataset.height' must be given together");
}

TEST(SceneConfig, MissingFileNamesIt) {
  try {
    pipeline::LoadSceneConfig("/nonexistent/scene.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/scene.yaml: file not found");
  }
}

TEST(SceneConfig, ARepeatedKeyIsAnErrorNamingBothLines) {
  EXPECT_EQ(ErrorOf("dataset: d\noutput: a\noutput: b\n"),
            "scene.yaml:3: 'output' is given twice, on lines 2 and 3; keep one");
  EXPECT_EQ(ErrorOf("dataset:\n  path: d\n  stride: 2\n  stride: 3\noutput: o\n"),
            "scene.yaml:4: 'dataset.stride' is given twice, on lines 3 and 4; keep one");
  EXPECT_EQ(ErrorOf("dataset: d\noutput: o\noptimizer:\n  plugin: x\n  options:\n    iterations: 5\n    iterations: 9\n"),
            "scene.yaml:7: 'optimizer.options.iterations' is given twice, on lines 6 and 7; keep one");
}

TEST(SceneConfig, MalformedInputThatOnceHungTheParserIsRefused) {
  // Found by fuzz_scene_config: a loop over the parser's documents never ended on this text.
  EXPECT_EQ(ErrorOf("\n  ,ath:: eoptimit:2"), "scene.yaml: the config is empty");
}

TEST(SceneConfig, AFieldSourceResolvesAgainstTheConfigFolder) {
  const auto config = ParseSceneConfig("dataset: scene\noutput: out\nfield: splats/point_cloud.ply\n", "scene.yaml",
                                       "/base");
  EXPECT_EQ(config.field, "/base/splats/point_cloud.ply");
  EXPECT_EQ(config.field_line, 3);
  EXPECT_EQ(ParseSceneConfig("dataset: scene\noutput: out\n", "scene.yaml", "/base").field, "");
  EXPECT_EQ(ErrorOf("dataset: scene\noutput: out\nfield: [a, b]\n"), "scene.yaml:3: 'field' must be a single value");
}
