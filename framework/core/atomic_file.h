// Atomic output: write to a temporary name beside the target and rename when complete, so a failed
// or interrupted run never leaves a half-written file that looks whole.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace ccgs::core {

// A temporary path in the same folder as `target`, keeping its extension (writers such as image
// encoders choose the format by extension): dir/.name.tmp-<pid>-<n>.ext
std::filesystem::path TemporaryPathFor(const std::filesystem::path& target);

// Calls write(temporary_path) and renames the result onto target. Throws, after removing the
// temporary, when write throws or leaves no file. The target's folder must exist.
void WriteFileAtomically(const std::filesystem::path& target,
                         const std::function<void(const std::filesystem::path&)>& write);

// Same, for writers that produce a byte stream.
void WriteStreamAtomically(const std::filesystem::path& target,
                           const std::function<void(std::ostream&)>& write, bool binary = true);

// Files that must change together (a field and its sidecar). Each is written to a temporary
// (Stage); Commit writes a journal listing the renames and removals, carries them out and
// removes the journal. Whoever next reads or writes the set calls CompleteFileSet first, which
// finishes a journal a killed writer left; so a kill at any moment leaves the old set or the new
// one, never one file of each. Uncommitted temporaries are removed on destruction.
class AtomicFileSet {
 public:
  explicit AtomicFileSet(std::filesystem::path journal) : journal_(std::move(journal)) {}
  ~AtomicFileSet();
  AtomicFileSet(const AtomicFileSet&) = delete;
  AtomicFileSet& operator=(const AtomicFileSet&) = delete;

  // Where to write `target` (in its folder, which must be the journal's).
  std::filesystem::path Stage(const std::filesystem::path& target);
  // `target` is to be removed by the commit.
  void Remove(const std::filesystem::path& target);
  void Commit();

 private:
  std::filesystem::path journal_;
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> renames_;  // temporary -> target
  std::vector<std::filesystem::path> removals_;
  bool committed_ = false;
};

// Removes temporaries of `target` (TemporaryPathFor names) left by processes that no longer run,
// e.g. killed while writing; returns how many.
int RemoveStaleTemporaries(const std::filesystem::path& target);

// Finishes the commit a journal describes, if one is there (a writer was killed mid-commit).
void CompleteFileSet(const std::filesystem::path& journal);

// Creates `dir` (and parents); throws naming the folder when it cannot be created or written.
void EnsureWritableDirectory(const std::filesystem::path& dir);

}  // namespace ccgs::core
