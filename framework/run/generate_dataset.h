// `ccgs generate` and `ccgs demo` write their dataset the way a run writes its output: into a
// staging folder that replaces DIR in one rename when every file is written (core::StagedOutput),
// so a full disk, an error or a signal never leaves a partial dataset that `ccgs info` accepts.
#pragma once

#include <filesystem>

#include "framework/synth/generate.h"

namespace ccgs::cli {

// Call inside a core::InterruptScope: a signal stops the generation and throws core::Interrupted,
// leaving `out` as it was. The summary names `out`, not the staging folder.
synth::GenerateSummary GenerateDataset(const synth::GenerateOptions& options, const std::filesystem::path& out,
                                       bool quiet);

}  // namespace ccgs::cli
