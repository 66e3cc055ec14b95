// A stage run in a process of its own (`isolate: true` in the scene config): a crash or a leak in
// a third-party plugin then ends or bloats only that process, and the host reports it and lives on.
//
// The host forks where it would have called the stage: the child inherits the plugin objects and
// the inputs as they are in memory, runs exactly the work the host would have run (inside the
// same StageCrashScope, so a crash still prints its line naming the stage, plugin and frame),
// sends every progress event to the parent and waits for its answer (a stop request reaches the
// stage as it would in-process), sends its log lines to the parent's log, writes the stage's
// outputs to a file in a private folder (stage_outputs.h) and ends with _exit(0). An exception in
// the child is written back instead and rethrown by the parent as the same type
// (ccgs::InputError or ccgs::Error) with the same message.
//
// The cost: one fork (copy-on-write: the inputs are not copied) and the outputs written and read
// once. A child has none of the parent's other threads: the ParallelFor pool starts afresh in it.
#pragma once

#include <functional>
#include <string>

#include "ccgs/sdk/status.h"
#include "framework/pipeline/stage_outputs.h"

namespace ccgs::pipeline {

using StageWork = std::function<void(const sdk::ProgressCallback& progress)>;

// Runs `work` in a child process and reads back into the outputs what `save` wrote there.
// Throws ccgs::Error when the child is ended by a signal:
//   segment stage (org.example.segmenter) crashed (SIGSEGV) in its isolated process
// or exits with a non-zero status, or leaves no outputs or corrupt ones; rethrows what the work
// threw in the child.
void RunIsolated(const std::string& stage, const std::string& plugin, const sdk::ProgressCallback& progress,
                 const StageWork& work, const std::function<void(StageWriter&)>& save,
                 const std::function<void(StageReader&)>& load);

// The one entry point of the runner: `work(progress)` in this process, or in a child when
// `isolate`, with `outputs` (each of a type stage_outputs.h writes) passed back from the child.
template <typename... Outputs>
void RunStage(bool isolate, const std::string& stage, const std::string& plugin,
              const sdk::ProgressCallback& progress, const StageWork& work, Outputs*... outputs) {
  if (!isolate) {
    work(progress);
    return;
  }
  RunIsolated(
      stage, plugin, progress, work, [&](StageWriter& w) { (Write(w, *outputs), ...); },
      [&](StageReader& r) { (Read(r, outputs), ...); });
}

}  // namespace ccgs::pipeline
