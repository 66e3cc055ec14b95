// The scene config file (YAML): which dataset, which plugin (and options) runs each stage, where
// outputs go. Unknown keys and wrong types are errors naming the file, line and key.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "framework/io/dataset.h"
#include "framework/pipeline/presets.h"
#include "framework/plugin/option_value.h"
#include "framework/scene/up_axis.h"

namespace ccgs::pipeline {

// The dataset section is io::DatasetOptions itself (path resolved against the config's folder).
using DatasetConfig = io::DatasetOptions;

struct StageConfig {
  std::string plugin;           // reverse-DNS plugin id
  plugin::OptionMap options;    // as written: one value, or a list's elements
  int line = 0;                 // where the stage's 'plugin' key is (1-based; 0 when not from a file)
  std::map<std::string, int> option_lines;  // where each option is, for messages
  // `isolate: true`: the stage runs in a child process of its own (stage_isolation.h), so that a
  // crash or a leak in its plugin cannot take the host down; its outputs come back through a file.
  bool isolate = false;
  // Segmenter only, `undistort_masks: true`: its masks are of the images as stored (mask files made
  // from a distorted camera's pictures, `ccgs segment --masks`); the host undistorts them as the
  // dataset undistorts the frames (io::Dataset::LabelsOfStoredImage). A no-op for pinhole frames.
  bool undistort_masks = false;
};

struct ExportConfig {
  std::vector<std::string> formats;  // exporter names, e.g. ply, glb, pcd, mesh
  bool per_object = false;
};

struct SceneConfig {
  std::filesystem::path source;  // the file this came from (for messages)
  // `preset: paper | ccgs` (default ccgs): fills the options it names that the stages leave unset
  // (presets.h); already applied to the stages' options when the config is loaded.
  Preset preset = Preset::kCcgs;
  DatasetConfig dataset;
  std::string output;            // output folder, resolved against the config file's folder
  // `field: FILE`: an existing Gaussian field (a 3DGS PLY) the stages start from, resolved against
  // the config file's folder. It fills the `field` option of every configured stage whose plugin
  // declares one and whose options leave it unset (the lift optimiser, the field_depth pointmaps).
  std::string field;
  int field_line = 0;
  std::optional<StageConfig> segmenter;
  std::optional<StageConfig> pointmap;
  std::optional<StageConfig> associator;
  std::optional<StageConfig> optimizer;
  std::optional<ExportConfig> exports;
  // `up: +z` (or -y, x,y,z …): the world's up axis in the dataset's coordinates, recorded in the
  // field's sidecar and used by every export; unset or `auto`: estimated from the camera poses
  // and the segmented point cloud (scene/up_axis.h).
  std::optional<scene::Vec3d> up;
  // `clean: true` (default): the run's final pass relabels each object's stray clusters
  // (scene/object_cleaning.h) before the field is written and exported; `false` keeps them.
  bool clean = true;

  // Checks that the configured stages can run in order (each has what it consumes) and the values
  // are in range; throws ccgs::InputError naming the file and the key.
  void Check() const;
};

// Reads and validates a config file. Throws ccgs::InputError naming the file (and line) at fault.
// `preset`, when given, replaces the file's own `preset:` (ccgs ablate runs one config in both).
SceneConfig LoadSceneConfig(const std::filesystem::path& file, std::optional<Preset> preset = std::nullopt);
// Parses config text; `source` names it in messages and relative paths resolve against `base_dir`.
SceneConfig ParseSceneConfig(const std::string& text, const std::filesystem::path& source,
                             const std::filesystem::path& base_dir, std::optional<Preset> preset = std::nullopt);

}  // namespace ccgs::pipeline
