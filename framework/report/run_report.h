// report.html of a result folder: one self-contained page (plots as inline SVG, images inlined,
// no script and no network) made from the files the run left there:
//   summary.json         the summary table, metrics (with their definitions), association figures
//   progress.jsonl       loss per term and Gaussian count over iterations (report/progress_log.h)
//   renders/             held-out renders beside the dataset's ground truth, with segmentation overlay
//   field.ply            per-object thumbnails (each object rendered alone) with Gaussian counts
//   masks/preview/       a few of the consistent id masks
//   export/objects.json  the exported files, linked
// Sections whose files are missing are left out, so the report of a run that is still going (or
// of a run without evaluation) shows what there is.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace ccgs::report {

struct RunReportOptions {
  std::string title;             // empty: "ccgs report — <folder name>"
  int max_views = 6;             // held-out views shown
  int max_objects = 64;          // object thumbnails rendered (largest first)
  int thumbnail_width = 128, thumbnail_height = 96;
  std::filesystem::path field;   // the field the thumbnails show; empty: <folder>/field.ply
  // An extra section: the ablation table of `ccgs ablate` ({"rows": [{"row", "label", figures...}]}).
  nlohmann::json ablation;
};

// Writes <result_dir>/report.html atomically and returns its path. Throws ccgs::InputError naming
// the folder when it holds no summary.json.
std::filesystem::path WriteRunReport(const std::filesystem::path& result_dir, const RunReportOptions& options = {});

// Same, from a summary given in memory ({"stages": [{"stage", "plugin", "seconds", "brief",
// "figures"}], "dataset", "total_seconds"}; what `ccgs eval field` has without a run), written to
// <dir>/report.html; the other files are looked for in `dir`.
std::filesystem::path WriteReport(const std::filesystem::path& dir, const nlohmann::json& summary,
                                  const RunReportOptions& options = {});

}  // namespace ccgs::report
