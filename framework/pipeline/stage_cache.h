// Resumable runs: the fingerprint of everything the optimiser's input depends on, the stage folder
// a run writes into its output (framework/stages, docs/STAGES.md), and reusing a previous output's
// folder when its fingerprint matches (`ccgs run --from optimise`).
#pragma once

#include <filesystem>
#include <span>

#include "ccgs/sdk/associator.h"
#include "framework/pipeline/scene_config.h"
#include "framework/stages/stage_store.h"

namespace ccgs::pipeline {

// The stages a run can start from or stop after, in order.
enum class Stage { kSegment, kPointmap, kAssociate, kOptimise };
// "segment", "pointmap", "associate", "optimise"; throws ccgs::InputError naming `what` and the choices.
Stage ParseStage(const std::string& name, const std::string& what);
const char* StageName(Stage stage);

// What the optimiser's input depends on: the stage format, the preset, the dataset section, the
// training frames as loaded (cameras, RGB and depth, hashed), and the segmenter, pointmap and
// associator plugins with their options. Optimiser options are not part of it.
stages::Fingerprint OptimiserInputFingerprint(const SceneConfig& config, std::span<const sdk::Frame> frames);

// Writes the optimiser's input (frames, consistent masks, P^s, the held-out views' cameras and
// RGB, the optimiser's plugin and options) into `stages_dir`.
void StoreOptimiserInput(const std::filesystem::path& stages_dir, const SceneConfig& config,
                         std::span<const sdk::Frame> frames, std::span<const sdk::Frame> held_out,
                         const sdk::AssociationResult& association, const stages::Fingerprint& fingerprint);

// The association of the previous output's stage folder (OUTPUT/stages), when its fingerprint is
// `fingerprint`. Throws ccgs::InputError when there is none, or naming each part that differs
// (e.g. "segmenter options changed"), so the user knows why the stages must run again.
sdk::AssociationResult ReuseAssociation(const std::filesystem::path& output, const stages::Fingerprint& fingerprint);

}  // namespace ccgs::pipeline
