#include "framework/cli/generate_dataset.h"

#include "framework/core/interrupt.h"
#include "framework/core/progress.h"
#include "framework/core/staged_output.h"

namespace ccgs::cli {

synth::GenerateSummary GenerateDataset(const synth::GenerateOptions& options, const std::filesystem::path& out,
                                       bool quiet) {
  options.Check();
  core::StagedOutput staged(out, "generate");
  core::ProgressReporter reporter(quiet ? core::ProgressReporter::Style::kSilent : core::ProgressReporter::Style::kAuto);
  const auto progress = [&](const sdk::ProgressEvent& event) {
    return !core::InterruptSignal() && reporter.Report(event);
  };
  synth::GenerateSummary summary;
  try {
    summary = synth::GenerateRoom(options, staged.path().string(), progress);
  } catch (const Error&) {
    core::ThrowIfInterrupted(out.string() + ": the previous dataset is unchanged");
    throw;
  }
  reporter.Finish();
  core::ThrowIfInterrupted(out.string() + ": the previous dataset is unchanged");
  staged.Commit();
  summary.out_dir = out.string();
  return summary;
}

}  // namespace ccgs::cli
