#include "framework/run/generate_dataset.h"

#include "framework/core/interrupt.h"
#include "framework/core/output_paths.h"
#include "framework/core/staged_output.h"

namespace ccgs::run {

synth::GenerateSummary GenerateDataset(const synth::GenerateOptions& options, const std::filesystem::path& out,
                                       const sdk::ProgressCallback& progress) {
  options.Check();
  core::CheckOutputApart(out, "output folder", {{options.mesh_path, "the mesh", false}});
  core::StagedOutput staged(out, "generate", core::StagedOutput::Contents::kDataset);
  const auto generate_progress = [&](const sdk::ProgressEvent& event) {
    return !core::InterruptSignal() && (!progress || progress(event));
  };
  synth::GenerateSummary summary;
  try {
    summary = synth::GenerateRoom(options, staged.path().string(), generate_progress);
  } catch (const Error&) {
    core::ThrowIfInterrupted(out.string() + ": the previous dataset is unchanged");
    throw;
  }
  core::ThrowIfInterrupted(out.string() + ": the previous dataset is unchanged");
  staged.Commit();
  summary.out_dir = out.string();
  return summary;
}

}  // namespace ccgs::run
