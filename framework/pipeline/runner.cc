#include "framework/pipeline/runner.h"

#include <cmath>
#include <cstdio>
#include <iomanip>
#include <map>
#include <sstream>
#include <filesystem>
#include <memory>
#include <optional>
#include <utility>

#include "framework/core/check.h"
#include "framework/core/crash_report.h"
#include "framework/core/spelling.h"
#include "framework/core/timer.h"
#include "framework/pipeline/stage_contract.h"
#include "framework/pipeline/stage_isolation.h"

namespace ccgs::pipeline {
namespace {

// Calls a plugin's stage method: a failed status, or an exception that escaped the plugin's own
// guard, becomes an error naming the stage and the plugin.
template <typename Call>
void CallStage(const char* stage, const std::string& plugin, Call&& call) {
  // A crash inside the plugin's code names the stage and the plugin (and the frame, when known).
  const core::StageCrashScope crash_scope(stage, plugin);
  sdk::Status status;
  try {
    status = call();
  } catch (const std::exception& e) {
    CCGS_THROW(stage << " stage (" << plugin << ") threw: " << e.what());
  } catch (...) {
    CCGS_THROW(stage << " stage (" << plugin << ") threw a non-standard exception");
  }
  CCGS_CHECK(status.ok(), stage << " stage (" << plugin << ") failed: " << status.message());
}

std::string Where(const SceneConfig& config, int line) {
  return config.source.string() + (line > 0 ? ":" + std::to_string(line) : "") + ": ";
}

// `masks` with its label image replaced by `labels` (the same frame, resampled): each mask's area
// counted again, masks no pixel keeps dropped, scores kept.
sdk::MaskSet MasksOfFrame(const sdk::MaskSet& masks, sdk::LabelImage labels) {
  std::map<sdk::label_t, std::int64_t> area;
  for (const sdk::label_t id : labels.pixels) {
    if (id != sdk::kNoObject) ++area[id];
  }
  sdk::MaskSet out;
  out.frame = masks.frame;
  out.labels = std::move(labels);
  for (const sdk::MaskInfo& info : masks.masks) {
    const auto it = area.find(info.id);
    if (it == area.end()) continue;
    out.masks.push_back({info.id, info.score, it->second});
  }
  return out;
}

}  // namespace

void CheckStagePlugins(const SceneConfig& config, const plugin::PluginHost& host) {
  std::string problems;
  auto add = [&](const std::string& line) { problems += (problems.empty() ? "" : "\n") + line; };
  const std::pair<const char*, const std::optional<StageConfig>*> stages[] = {
      {"segmenter", &config.segmenter}, {"pointmap", &config.pointmap},
      {"associator", &config.associator}, {"optimizer", &config.optimizer}};
  for (const auto& [kind, stage] : stages) {
    if (!*stage) continue;
    const StageConfig& s = **stage;
    const plugin::PluginInfo* info = host.Find(s.plugin);
    if (!info || info->kind != kind) {
      std::string known;
      std::vector<std::string> ids;
      for (const auto& p : host.plugins()) {
        ids.push_back(p.id);
        if (p.kind == kind) known += (known.empty() ? "" : ", ") + p.id;
      }
      // A plugin the host found but refused (another ABI, say) was reported when it was loaded.
      bool refused = false;
      for (const auto& d : host.diagnostics()) {
        refused = refused || (d.level == plugin::Diagnostic::Level::kRefused && d.plugin_id == s.plugin);
      }
      const std::string what = info      ? "'" + s.plugin + "' is a " + info->kind + " plugin"
                               : refused ? "'" + s.plugin + "' was refused (see above)"
                                         : "'" + s.plugin + "' was not found" + core::DidYouMean(s.plugin, ids);
      add(Where(config, s.line) + "'" + kind + ".plugin' " + what + " (" + kind +
          " plugins: " + (known.empty() ? "none" : known) + ")");
      continue;
    }
    for (const auto& problem : host.CheckOptions(s.plugin, s.options)) {
      const auto line = s.option_lines.find(problem.key);
      add(Where(config, line == s.option_lines.end() ? s.line : line->second) + "'" + kind + ".options." +
          problem.key + "' " + problem.message + " (plugin " + s.plugin + ")");
    }
  }
  if (!problems.empty()) throw InputError(problems);
}

SceneConfig WithFieldSource(const SceneConfig& config, const plugin::PluginHost& host) {
  SceneConfig out = config;
  if (config.field.empty()) return out;
  for (auto* stage : {&out.segmenter, &out.pointmap, &out.associator, &out.optimizer}) {
    if (!*stage || (*stage)->options.count("field")) continue;
    const plugin::PluginInfo* info = host.Find((*stage)->plugin);
    if (!info) continue;
    for (const auto& spec : info->options) {
      if (spec.key != "field") continue;
      (*stage)->options["field"] = config.field;
      (*stage)->option_lines["field"] = config.field_line;
    }
  }
  return out;
}

PipelineResult PipelineRunner::Run(const SceneConfig& given, std::span<const sdk::Frame> frames,
                                   const RunControl& control) const {
  const SceneConfig config = WithFieldSource(given, host_);
  CheckStagePlugins(config, host_);
  const bool reuse = control.reused_association != nullptr;
  const bool optimise = control.until.empty() || control.until == "optimise";
  if (!config.field.empty()) {
    std::error_code error;
    CCGS_CHECK_INPUT(std::filesystem::is_regular_file(config.field, error),
                     Where(config, config.field_line) << "'field' " << config.field << " is not a file");
  }
  CCGS_CHECK_INPUT(!frames.empty(), config.dataset.path << ": the dataset has no frames to run on");
  // Create every plugin first: a bad id or option fails before any long work starts.
  std::shared_ptr<sdk::Segmenter> segmenter;
  std::shared_ptr<sdk::PointmapProvider> pointmap;
  std::shared_ptr<sdk::Associator> associator;
  std::shared_ptr<sdk::GaussianOptimizer> optimizer;
  const bool until_segment = control.until == "segment", until_pointmap = control.until == "pointmap";
  if (config.segmenter && !reuse) {
    segmenter = host_.CreateSegmenter(config.segmenter->plugin, config.segmenter->options);
  }
  if (config.pointmap && !reuse && !until_segment) {
    pointmap = host_.CreatePointmapProvider(config.pointmap->plugin, config.pointmap->options);
  }
  if (config.associator && !reuse && !until_segment && !until_pointmap) {
    associator = host_.CreateAssociator(config.associator->plugin, config.associator->options);
  }
  if (config.optimizer && optimise) {
    optimizer = host_.CreateOptimizer(config.optimizer->plugin, config.optimizer->options);
  }

  PipelineResult result;
  auto keep_going = [&](const sdk::ProgressEvent& event) {
    const bool go = sdk::ReportProgress(progress_, event);
    if (!go) result.stopped_early = true;
    return go;
  };
  // The progress a stage's work reports through: where a stage that works on all frames at once
  // is, for a crash report (in the process that runs it), then on to keep_going.
  auto noting_where = [](const sdk::ProgressCallback& report) {
    return [&report](const sdk::ProgressEvent& event) {
      if (event.total > 0) {
        core::StageCrashScope::SetWhere("after " + std::to_string(event.done) + " of " +
                                        std::to_string(event.total) + " " + event.step + " steps");
      }
      return report(event);
    };
  };

  if (segmenter) {
    core::Timer timer;
    const std::string& id = config.segmenter->plugin;
    const StageOf by{"segment", id};
    RunStage(config.segmenter->isolate, "segment", id, keep_going, [&](const sdk::ProgressCallback& report) {
      result.masks.resize(frames.size());
      std::int64_t mask_count = 0;
      for (std::size_t i = 0; i < frames.size(); ++i) {
        CallStage("segment", id, [&] {
          core::StageCrashScope::SetWhere("on frame " + std::to_string(frames[i].index) + " (" + frames[i].name + ")");
          return segmenter->Segment(frames[i], &result.masks[i]);
        });
        CheckMaskSet(result.masks[i], frames[i], by);
        result.masks[i].frame = frames[i].index;
        mask_count += static_cast<std::int64_t>(result.masks[i].masks.size());
        if (!report({"segment", static_cast<std::int64_t>(i + 1), static_cast<std::int64_t>(frames.size()),
                     {{"masks", double(mask_count)}}})) {
          result.masks.resize(i + 1);
          break;
        }
      }
    }, &result.masks);
    if (config.segmenter->isolate) {
      // What came back from the child, checked as the loop checked it there.
      CCGS_CHECK(result.masks.size() <= frames.size(), "segment stage (" << id << ") returned " << result.masks.size()
                                                                          << " mask sets for " << frames.size()
                                                                          << " frames");
      for (std::size_t i = 0; i < result.masks.size(); ++i) {
        CheckMaskSet(result.masks[i], frames[i], by);
        CCGS_CHECK(result.masks[i].frame == frames[i].index,
                   "segment stage (" << id << ") returned the mask set of frame " << result.masks[i].frame << " as "
                                     << frames[i].name);
      }
    }
    const bool undistort = config.segmenter->undistort_masks && control.labels_of_stored_image;
    if (undistort) {
      // Masks of the images as stored, into the frames as loaded.
      for (std::size_t i = 0; i < result.masks.size(); ++i) {
        result.masks[i] = MasksOfFrame(result.masks[i], control.labels_of_stored_image(frames[i], result.masks[i].labels));
        CheckMaskSet(result.masks[i], frames[i], by);
      }
    }
    std::int64_t mask_count = 0;
    for (const auto& m : result.masks) mask_count += static_cast<std::int64_t>(m.masks.size());
    char brief[128];
    std::snprintf(brief, sizeof brief, "%zu frames, %.1f masks per frame%s", result.masks.size(),
                  result.masks.empty() ? 0.0 : double(mask_count) / result.masks.size(),
                  undistort ? " (undistorted with the frames)" : "");
    result.stages.push_back({"segment", id, timer.Seconds(),
                             {brief, {{"frames", double(result.masks.size())}, {"masks", double(mask_count)}}}});
  }
  if (result.stopped_early) return result;

  if (pointmap) {
    core::Timer timer;
    const std::string& id = config.pointmap->plugin;
    RunStage(config.pointmap->isolate, "pointmap", id, keep_going, [&](const sdk::ProgressCallback& report) {
      CallStage("pointmap", id, [&] { return pointmap->Compute(frames, noting_where(report), &result.pointmaps); });
    }, &result.pointmaps);
    CCGS_CHECK(result.stopped_early || result.pointmaps.size() == frames.size(),
               "pointmap stage (" << id << ") returned " << result.pointmaps.size() << " pointmaps for "
                                  << frames.size() << " frames");
    for (std::size_t i = 0; i < result.pointmaps.size() && i < frames.size(); ++i)
      CheckPointmap(result.pointmaps[i], frames[i], {"pointmap", id});
    std::int64_t valid = 0;
    for (const auto& map : result.pointmaps) {
      for (float c : map.confidence) valid += c > 0;
    }
    CCGS_CHECK_INPUT(result.stopped_early || frames.empty() || valid > 0,
                     "pointmap stage (" << id << ") found no valid 3D point in any of the " << frames.size()
                                        << " frames: every depth reading is missing or out of range (check the "
                                           "dataset's depth images and depth scale)");
    result.stages.push_back({"pointmap", id, timer.Seconds(),
                             {std::to_string(result.pointmaps.size()) + " pointmaps, " + std::to_string(valid) +
                                  " valid points",
                              {{"pointmaps", double(result.pointmaps.size())}, {"valid_points", double(valid)}}}});
  }
  if (result.stopped_early) return result;

  if (associator) {
    core::Timer timer;
    const std::string& id = config.associator->plugin;
    sdk::AssociationInput input{frames.first(result.masks.size()), result.masks, result.pointmaps};
    RunStage(config.associator->isolate, "associate", id, keep_going, [&](const sdk::ProgressCallback& report) {
      CallStage("associate", id, [&] { return associator->Associate(input, noting_where(report), &result.association); });
    }, &result.association);
    if (!result.stopped_early) CheckAssociation(result.association, input.frames, {"associate", id});
    result.stages.push_back({"associate", id, timer.Seconds(), result.association.summary});
  }
  if (reuse) {
    result.association = *control.reused_association;
    CCGS_CHECK_INPUT(result.association.masks.size() == frames.size(),
                     "the stage folder holds " << result.association.masks.size() << " mask sets for "
                                               << frames.size() << " training frames");
    result.stages.push_back({"associate", "", 0.0, result.association.summary});
  }
  if (result.stopped_early) return result;

  if (optimizer) {
    core::Timer timer;
    const std::string& id = config.optimizer->plugin;
    CCGS_CHECK(result.association.masks.size() == frames.size(),
               "optimise stage (" << id << "): the associator returned " << result.association.masks.size()
                                  << " mask sets for " << frames.size() << " frames");
    sdk::OptimizationInput input{frames, result.association.masks, &result.association.cloud};
    sdk::StageSummary summary;
    RunStage(config.optimizer->isolate, "optimise", id, keep_going, [&](const sdk::ProgressCallback& report) {
      CallStage("optimise", id,
                [&] { return optimizer->Optimize(input, noting_where(report), &result.field, &summary); });
    }, &result.field, &summary);
    CheckField(result.field, {"optimise", id});
    result.has_field = true;
    result.stopped_early = result.stopped_early || summary.stopped_early;
    result.stages.push_back({"optimise", id, timer.Seconds(), summary});
  }
  // The final pass, over a trained field (a run stopped before the optimiser has none).
  if (result.has_field) result.up = ResolveUpAxis(config, frames, result.association.cloud, &result.stages);
  if (result.has_field && config.clean) {
    core::Timer timer;
    result.clean = scene::CleanObjectLabels(result.field);
    sdk::StageSummary summary;
    summary.brief = result.clean->Brief();
    summary.figures = {{"moved", double(result.clean->moved)}, {"radius", result.clean->radius},
                       {"spacing", result.clean->spacing}};
    result.stages.push_back({"clean", "", timer.Seconds(), summary});
  }
  return result;
}

scene::UpAxis ResolveUpAxis(const SceneConfig& config, std::span<const sdk::Frame> frames,
                            const sdk::SegmentedPointCloud& cloud, std::vector<StageRecord>* stages) {
  core::Timer timer;
  scene::UpAxis up;
  sdk::StageSummary summary;
  if (config.up) {
    up.up = *config.up;
    up.source = "config";
    summary.brief = "up " + up.Name() + " (from " + config.source.filename().string() + ")";
  } else {
    std::vector<sdk::Camera> cameras;
    cameras.reserve(frames.size());
    for (const sdk::Frame& f : frames) cameras.push_back(f.camera);
    const scene::UpEstimate estimate = scene::EstimateUpAxis(cameras, cloud.xyz);
    up = estimate.axis;
    std::ostringstream brief;
    brief << "up " << up.Name() << " (" << up.source;
    if (estimate.plane_used) {
      brief << ": a plane of " << std::lround(estimate.plane_fraction * 100) << "% of P^s, "
            << std::setprecision(2) << std::fixed << estimate.plane_angle_degrees << " deg from the cameras' mean up";
    }
    brief << ")";
    summary.brief = brief.str();
    summary.figures = {{"camera_spread_degrees", estimate.camera_spread_degrees},
                       {"plane_angle_degrees", estimate.plane_angle_degrees},
                       {"plane_fraction", estimate.plane_fraction}};
  }
  if (stages) stages->push_back({"up", "", timer.Seconds(), summary});
  return up;
}

std::string FormatSummary(const std::vector<StageRecord>& stages, double total_seconds) {
  std::string text = "stage       time      plugin                              result\n";
  char line[512];
  for (const auto& s : stages) {
    // The columns are formatted, the result is appended whole: a long one (the cleaning pass
    // lists every object it changed) must not be cut off along with its line end.
    std::snprintf(line, sizeof line, "%-10s %7.2fs   %-34s  ", s.stage.c_str(), s.seconds,
                  s.plugin.empty() ? "-" : s.plugin.c_str());
    text += line + s.summary.brief + "\n";
  }
  std::snprintf(line, sizeof line, "total      %7.2fs   peak memory %.0f MiB\n", total_seconds,
                core::PeakMemoryBytes() / 1048576.0);
  text += line;
  return text;
}

}  // namespace ccgs::pipeline
