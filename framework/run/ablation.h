// The CCGS paper's Table 3 as a controller, for `ccgs ablate` and host applications: the config's
// pipeline run in each preset (`paper`, `ccgs`; docs/DEVIATIONS.md) as four rows that differ only
// in the association and the optimiser's plane terms —
//   baseline            video2d association, no plane regularisation, no split projection
//   +pointmap assoc.    pointmap association, no plane terms
//   +plane reg.         pointmap association, L_plane
//   +split projection   pointmap association, L_plane and plane-projected splits (the full method)
// — plus the full method (ccgs preset) at each plane_knn asked for, every row on each scene, each
// field scored by the caller's scorer (held-out views and ground truth: eval/ in the tool), the
// figures averaged over the scenes, and the table written as OUTPUT/ablate/report.html.
//
// A row keeps its figures, not its outputs: it runs with RunOptions::write_outputs = false, so
// nothing is staged, locked or written for it (`ccgs run` on the same config with the row's
// options gives that folder); only the table's report is written.
#pragma once

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ccgs/sdk/sdk.h"
#include "framework/io/dataset.h"
#include "framework/pipeline/presets.h"
#include "framework/plugin/plugin_host.h"

namespace ccgs::run {

struct AblationRow {
  const char* name;        // "baseline", "pointmap", "plane", "split"
  const char* label;       // for the table
  const char* associator;  // plugin id
  bool plane_regularization;
  bool split_projection;
};
// The table's four rows, in order.
const std::vector<AblationRow>& AblationRows();

struct AblationOptions {
  std::filesystem::path config;  // the scene config (dataset with ground truth; segmenter, pointmap, optimizer)
  std::vector<pipeline::Preset> presets = {pipeline::Preset::kPaper, pipeline::Preset::kCcgs};
  std::vector<int> plane_knn;    // the full method (ccgs preset) at each, after the preset rows
  std::vector<std::string> scenes;  // dataset folders, each row on each (empty: the config's own)
  int iterations = 0;            // optimiser iterations per row (0: the preset's or config's)
};

// A row's field scored on its dataset: named figures (e.g. miou_s, miou_m, miou_3d, chamfer, psnr).
using FieldScorer = std::function<sdk::Figures(const sdk::GaussianField& field, const io::Dataset& dataset)>;

struct AblationTable {
  nlohmann::json rows = nlohmann::json::array();        // one per row (means over the scenes)
  nlohmann::json scene_rows = nlohmann::json::array();  // one per row and scene, with several scenes
  std::filesystem::path report;  // OUTPUT/ablate/report.html
  double seconds = 0;
};

// Checks the options (ccgs::InputError naming the config, or the option), checks that the ablate
// folder lies apart from every input, runs every row through `host` with `progress` and writes
// the report.
AblationTable RunAblation(const AblationOptions& options, const plugin::PluginHost& host,
                          const sdk::ProgressCallback& progress, const FieldScorer& score);

}  // namespace ccgs::run
