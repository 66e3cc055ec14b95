// The run's stage outputs on disk (RESULT/stages/): what the optimiser stage takes — the training
// frames, their consistent masks and the segmented point cloud P^s — and its options, in a
// documented, versioned form (docs/STAGES.md) with a fingerprint of everything that produced them.
// `ccgs run --from optimise` reuses a matching folder instead of segmenting and associating again,
// and `ccgs-train` (the compute core's train-only tool) trains from it on a machine that has none
// of the dataset readers. Standard library and JSON only, so the compute core builds it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ccgs/sdk/types.h"

namespace ccgs::stages {

inline constexpr int kStageFormatVersion = 1;
// The folder inside a result folder, and the optimiser input's manifest inside it.
inline constexpr std::string_view kStagesFolder = "stages";
inline constexpr std::string_view kOptimiserInputManifest = "optimise_input.json";

// FNV-1a 64 of bytes, as 16 lowercase hex digits: the checksum of every stored array and the
// fingerprint of a stage's inputs.
std::string Fnv1a64Hex(std::string_view bytes);

// A fingerprint built from named parts (dataset files, plugin ids, options …), in the order added.
// Two runs whose parts are equal get the same fingerprint; `Describe` lists the parts for messages.
class Fingerprint {
 public:
  void Add(std::string_view key, std::string_view value);
  std::string Hex() const { return Fnv1a64Hex(text_); }
  const std::vector<std::pair<std::string, std::string>>& parts() const { return parts_; }

 private:
  std::string text_;
  std::vector<std::pair<std::string, std::string>> parts_;
};

// What the optimiser stage takes, and how it is to run.
struct OptimiserInput {
  std::string fingerprint;  // of the stages that produced it (dataset, segmenter, pointmap, associator)
  std::vector<std::pair<std::string, std::string>> fingerprint_parts;  // what went into it, for messages
  std::vector<sdk::Frame> frames;   // training frames: camera, RGB, depth when the dataset has it
  std::vector<sdk::MaskSet> masks;  // consistent masks, one per frame
  sdk::SegmentedPointCloud cloud;   // P^s
  std::vector<sdk::Frame> held_out;  // held-out views (camera and RGB only), for scoring a field
  std::string optimiser_plugin;     // the optimiser stage's plugin id
  std::vector<std::pair<std::string, std::string>> optimiser_options;  // as the config gave them
};

// Writes `input` into `stages_dir` (created): the manifest and one file per array, each with its
// byte size and checksum in the manifest. The manifest is written last and atomically, so a
// folder without one (a writer stopped half-way) is never read as complete.
void WriteOptimiserInput(const std::filesystem::path& stages_dir, const OptimiserInput& input);

// Reads what WriteOptimiserInput wrote. Throws ccgs::InputError naming the file and the problem
// (missing manifest, another format version, a size or checksum that does not match, sizes that
// disagree with the cameras).
OptimiserInput ReadOptimiserInput(const std::filesystem::path& stages_dir);

// The manifest's fingerprint, or "" when the folder holds no complete optimiser input.
std::string StoredFingerprint(const std::filesystem::path& stages_dir);

}  // namespace ccgs::stages
