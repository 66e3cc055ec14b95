// Named presets of a scene config (`preset: paper | ccgs`). `paper` reproduces the CCGS paper as
// written (adjacent-frame association, the full 3DGS schedule and learning rates, no caps beyond
// memory); `ccgs` (the default) is this project's method. A preset fills, for the in-tree plugins
// it names, the options a config leaves unset; an option the config sets always wins. The table
// below is the one list of deviations: docs/DEVIATIONS.md shows it with the measured reasons, and
// a test checks that the two agree and that the `ccgs` column is the plugins' own defaults.
#pragma once

#include <string>
#include <vector>

namespace ccgs::pipeline {

struct SceneConfig;

enum class Preset { kCcgs, kPaper };

// One option on which the two presets differ.
struct PresetOption {
  std::string plugin;  // reverse-DNS plugin id
  std::string key;     // option key
  std::string paper;   // value under `preset: paper`
  std::string ccgs;    // value under `preset: ccgs` (the plugin's default)
};

const std::vector<PresetOption>& PresetTable();

// "paper" or "ccgs"; anything else throws std::invalid_argument listing both.
Preset ParsePreset(const std::string& name);
const char* PresetName(Preset preset);

// Fills the options of `config`'s stages the preset names and the config leaves unset.
void ApplyPreset(Preset preset, SceneConfig* config);

}  // namespace ccgs::pipeline
