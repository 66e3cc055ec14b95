#include "framework/pipeline/presets.h"

#include <stdexcept>

#include "framework/pipeline/scene_config.h"

namespace ccgs::pipeline {
namespace {

constexpr const char* kPointmapAssociator = "org.ccgs.associator.pointmap";
constexpr const char* kCcgsOptimizer = "org.ccgs.optimizer.ccgs";
// "No cap beyond memory": larger than any field that fits in one machine's memory.
constexpr const char* kUnlimited = "1000000000";

}  // namespace

const std::vector<PresetOption>& PresetTable() {
  static const std::vector<PresetOption> table = {
      {kPointmapAssociator, "mode", "adjacent", "accumulated"},
      {kPointmapAssociator, "merge_min_frames", "0", "3"},
      {kCcgsOptimizer, "iterations", "30000", "700"},
      {kCcgsOptimizer, "lr_sh_dc", "2.5e-3", "2e-2"},
      {kCcgsOptimizer, "lr_sh_rest", "1.25e-4", "1e-3"},
      {kCcgsOptimizer, "lr_scaling", "5e-3", "1e-2"},
      {kCcgsOptimizer, "max_gaussians", kUnlimited, "150000"},
      {kCcgsOptimizer, "max_growth", kUnlimited, "4"},
      {kCcgsOptimizer, "max_initial_gaussians", kUnlimited, "50000"},
  };
  return table;
}

Preset ParsePreset(const std::string& name) {
  if (name == "ccgs") return Preset::kCcgs;
  if (name == "paper") return Preset::kPaper;
  throw std::invalid_argument("expected 'paper' (the CCGS paper as written) or 'ccgs' (this project's method), got '" +
                              name + "'");
}

const char* PresetName(Preset preset) { return preset == Preset::kPaper ? "paper" : "ccgs"; }

void ApplyPreset(Preset preset, SceneConfig* config) {
  for (auto* stage : {&config->segmenter, &config->pointmap, &config->associator, &config->optimizer}) {
    if (!*stage) continue;
    for (const PresetOption& option : PresetTable()) {
      if (option.plugin != (*stage)->plugin) continue;
      (*stage)->options.emplace(option.key, preset == Preset::kPaper ? option.paper : option.ccgs);
    }
  }
}

}  // namespace ccgs::pipeline
