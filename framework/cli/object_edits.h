// The object edits of `ccgs edit` that change which Gaussians form which object and what objects
// are called: --clean, --merge A,B, --split ID, --rename ID:NAME. Applied through the scene graph,
// before the geometric edits (remove, move, rotate, extract), in the order clean, merge, split, rename.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "framework/scene/scene_graph.h"

namespace ccgs::cli {

struct ObjectEditArgs {
  bool clean = false;
  std::vector<std::string> merge;   // "A,B": B's Gaussians become A's
  std::vector<sdk::label_t> split;
  std::vector<std::string> rename;  // "ID:NAME"
  double split_radius = 0;          // 0: from the field's spacing

  bool any() const { return clean || !merge.empty() || !split.empty() || !rename.empty(); }
  // Throws UsageError for a malformed value (before the field is read).
  void Check() const;
};

void AddObjectEditOptions(CLI::App& command, ObjectEditArgs& args);

// Applies the edits; appends one JSON record per edit to `done` (the clean record lists, per
// object that changed, how many Gaussians went where).
void ApplyObjectEdits(scene::SceneGraph& graph, const ObjectEditArgs& args, nlohmann::json& done);

}  // namespace ccgs::cli
