// An output folder written as one transaction: everything goes into a staging folder beside the
// target, and the target is replaced by it in one rename at the end. Until then the previous
// complete output stays untouched; a failed, interrupted or killed run never leaves a mix of two
// runs' files under the target's name.
//
//   core::StagedOutput out("out/room", "run");   // lock, clean up after killed runs, stage
//   WriteEverything(out.path());                  // .room.staging-<pid>/…
//   out.Commit();                                  // out/room is now the new output
//
// Beside the target (same folder, so the rename never crosses file systems):
//   .NAME.lock            advisory lock (flock) holding the writer's pid; a second writer fails at once
//   .NAME.staging-PID     the output being written
//   .NAME.previous-PID    the replaced output, only when the file system cannot swap two folders
// A later writer removes staging and previous folders left by a killed one (it holds the lock, so
// nobody else can be using them) and restores a previous output whose swap was cut short.
#pragma once

#include <filesystem>
#include <string>

namespace ccgs::core {

class StagedOutput {
 public:
  // What the folder holds: a command's result (run, export, demo), or a dataset (generate). A
  // result never replaces a dataset and a dataset never replaces a result; each carries its own
  // marker.
  enum class Contents { kResult, kDataset };

  // Takes the lock on `target`, cleans up after killed writers and creates an empty staging
  // folder. `command` ("run", "export", …) is recorded in the output's marker file. Throws
  // ccgs::InputError naming the folder when it cannot be written, when another process holds the
  // lock (naming its pid), or when `target` exists and is not a folder ccgs wrote (so a run never
  // replaces, say, a home folder named by mistake, or a dataset).
  StagedOutput(const std::filesystem::path& target, const std::string& command,
               Contents contents = Contents::kResult);
  // Removes the staging folder unless committed or kept; releases the lock.
  ~StagedOutput();
  StagedOutput(const StagedOutput&) = delete;
  StagedOutput& operator=(const StagedOutput&) = delete;

  // Where to write: the staging folder.
  const std::filesystem::path& path() const { return staging_; }
  // The final folder, as given.
  const std::filesystem::path& target() const { return target_; }
  // Where a path inside the staging folder will be once committed (for what a command prints).
  std::filesystem::path FinalPathOf(const std::filesystem::path& staged) const;

  // Replaces the target with the staging folder in one rename and removes the previous output.
  void Commit();
  // Keeps what was staged under `partial` (replacing an earlier partial output) instead of the
  // target; the target stays as it was. Returns the folder's name.
  std::filesystem::path KeepAs(const std::filesystem::path& partial);

  // `message` with every staging folder this process created replaced by the output folder it
  // stands for, as the user named it: a write that fails inside the staging folder is reported as
  // "OUTPUT/field.ply: write failed", not ".OUTPUT.staging-PID/field.ply" (a folder that is
  // removed by the time the message is read).
  static std::string InUserTerms(std::string message);

  // The file every staged output holds, so a later writer knows the folder is ccgs's to replace.
  static constexpr const char* kMarkerName = ".ccgs-output";
  // The file a dataset written by `ccgs generate` holds instead (so no result replaces it).
  static constexpr const char* kDatasetMarkerName = ".ccgs-dataset";

 private:
  void CleanUpAfterKilledWriters();
  void PlaceStagingAt(const std::filesystem::path& destination);

  std::filesystem::path target_;   // as given (for messages)
  std::filesystem::path resolved_; // absolute, through symbolic links of the folder itself
  std::filesystem::path staging_;
  std::filesystem::path lock_path_;
  Contents contents_ = Contents::kResult;
  int lock_fd_ = -1;
  bool done_ = false;
};

// True when `path` is missing, an empty folder, or a folder holding StagedOutput's marker for
// `contents` (a dataset written before datasets had their own marker: a .ccgs-output saying
// "written by ccgs generate").
bool IsReplaceableOutput(const std::filesystem::path& path,
                         StagedOutput::Contents contents = StagedOutput::Contents::kResult);
// True when `path` is a folder that `ccgs generate` wrote.
bool IsGeneratedDataset(const std::filesystem::path& path);

}  // namespace ccgs::core
