// Runs the configured stages in order — segment, pointmaps, associate, optimise — through plugins
// from one PluginHost, reporting progress through one callback and timing every stage.
#pragma once

#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "ccgs/sdk/sdk.h"
#include "framework/pipeline/scene_config.h"
#include "framework/plugin/plugin_host.h"
#include "framework/scene/object_cleaning.h"
#include "framework/scene/up_axis.h"

namespace ccgs::pipeline {

struct StageRecord {
  std::string stage;   // "segment", "pointmap", "associate", "optimise", or a step a host adds
  std::string plugin;  // plugin id ("" for built-in steps)
  double seconds = 0;
  sdk::StageSummary summary;
};

struct PipelineResult {
  std::vector<sdk::MaskSet> masks;         // per frame, as segmented (frame-local ids)
  std::vector<sdk::Pointmap> pointmaps;    // per frame
  sdk::AssociationResult association;      // consistent masks + P^s
  sdk::GaussianField field;
  std::vector<StageRecord> stages;         // in the order they ran
  bool stopped_early = false;              // the progress callback asked to stop
  bool has_field = false;
  // The world's up axis: the config's `up`, else estimated from the cameras and P^s (source
  // "default" when neither says anything).
  scene::UpAxis up;
  // The final pass over the field's labels (config `clean`, on by default): strays relabelled.
  std::optional<scene::CleanSummary> clean;
};

// Which part of the configured stages a run does (`ccgs run --from / --until`).
struct RunControl {
  // Stop after this stage ("" = after the last configured one): `associate` gives the masks, P^s
  // and the stage folder without a field.
  std::string until;
  // The association's result taken from a stage folder instead of segmenting, computing pointmaps
  // and associating (those plugins are then not created).
  const sdk::AssociationResult* reused_association = nullptr;
  // For a segmenter stage with `undistort_masks: true`: a frame's labels of its image as stored, in
  // the frame as loaded (run::StartRun passes io::Dataset::LabelsOfStoredImage). Unset: the masks
  // are taken as they come.
  std::function<sdk::LabelImage(const sdk::Frame&, const sdk::LabelImage&)> labels_of_stored_image;
};

class PipelineRunner {
 public:
  PipelineRunner(const plugin::PluginHost& host, sdk::ProgressCallback progress)
      : host_(host), progress_(std::move(progress)) {}

  // Runs every configured stage on `frames`. Every stage's options are checked against its
  // plugin's table (CheckStagePlugins), then every plugin is created, before any stage runs, so a
  // typo in the last stage's options fails in the first second.
  // Throws ccgs::Error naming the stage and plugin when a stage fails.
  PipelineResult Run(const SceneConfig& config, std::span<const sdk::Frame> frames,
                     const RunControl& control = {}) const;

 private:
  const plugin::PluginHost& host_;
  sdk::ProgressCallback progress_;
};

// Checks each configured stage's plugin id (found, and of the stage's kind) and options against the
// plugin's declared table, creating nothing. Throws ccgs::InputError with one line per problem,
// each naming the config file, line and key, e.g.
//   scene.yaml:7: 'segmenter.options.k' must be a number > 0, got 'six' (plugin org.ccgs.segmenter.rgbd)
void CheckStagePlugins(const SceneConfig& config, const plugin::PluginHost& host);

// The run's world up axis: the config's `up`, else scene::EstimateUpAxis over the frames' cameras
// and P^s. Appends an "up" step saying which (when `stages` is given).
scene::UpAxis ResolveUpAxis(const SceneConfig& config, std::span<const sdk::Frame> frames,
                            const sdk::SegmentedPointCloud& cloud, std::vector<StageRecord>* stages = nullptr);

// The config with its `field:` given to every stage whose plugin declares a `field` option that
// the stage leaves unset (unknown plugins are left for CheckStagePlugins to report).
SceneConfig WithFieldSource(const SceneConfig& config, const plugin::PluginHost& host);

// A fixed-width table of the stages (time, plugin, brief) and the run's totals.
std::string FormatSummary(const std::vector<StageRecord>& stages, double total_seconds);

}  // namespace ccgs::pipeline
