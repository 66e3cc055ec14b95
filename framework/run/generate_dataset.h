// Dataset generation as a transaction, for `ccgs generate`, `ccgs demo` and host applications: the
// generated room is written into a staging folder that replaces DIR in one rename when every file
// is written (core::StagedOutput), so a full disk, an error or a signal never leaves a partial
// dataset that `ccgs info` accepts.
#pragma once

#include <filesystem>

#include "ccgs/sdk/types.h"
#include "framework/synth/generate.h"

namespace ccgs::run {

// `progress` may return false to stop. Inside a core::InterruptScope a signal stops the generation
// and throws core::Interrupted, leaving `out` as it was. The summary names `out`, not the staging
// folder.
synth::GenerateSummary GenerateDataset(const synth::GenerateOptions& options, const std::filesystem::path& out,
                                       const sdk::ProgressCallback& progress = {});

}  // namespace ccgs::run
