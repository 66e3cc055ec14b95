// Atomic output: write to a temporary name beside the target and rename when complete, so a failed
// or interrupted run never leaves a half-written file that looks whole.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace ccgs::core {

// A temporary path in the same folder as `target`, keeping its extension (writers such as image
// encoders choose the format by extension): dir/.name.tmp-<pid>-<n><random>.ext. The name is not
// predictable (a random part), but only a name: CreateTemporaryFor makes the file.
std::filesystem::path TemporaryPathFor(const std::filesystem::path& target);

// Creates an empty temporary for `target` in its folder (O_CREAT | O_EXCL | O_NOFOLLOW, mode
// 0600: never an existing file or a planted link) and returns its path.
std::filesystem::path CreateTemporaryFor(const std::filesystem::path& target);

// Size and a 64-bit checksum (16 hex digits) of a file's bytes; throws naming the file when it
// cannot be read.
struct FileDigest {
  std::uint64_t bytes = 0;
  std::string checksum;
  bool operator==(const FileDigest&) const = default;
};
FileDigest DigestFile(const std::filesystem::path& path);
// The same checksum of bytes in memory.
std::string ChecksumOf(const std::string& bytes);

// Calls write(temporary_path) and renames the result onto target. Throws, after removing the
// temporary, when write throws or leaves no file. The target's folder must exist.
void WriteFileAtomically(const std::filesystem::path& target,
                         const std::function<void(const std::filesystem::path&)>& write);

// Same, for writers that produce a byte stream.
void WriteStreamAtomically(const std::filesystem::path& target,
                           const std::function<void(std::ostream&)>& write, bool binary = true);

// Files that must change together (a field and its sidecar). Each is written to a temporary
// (Stage, created 0600 with O_EXCL in the target's folder); Commit writes a journal listing the
// renames (with each temporary's size and checksum) and removals, carries them out and removes
// the journal. Whoever next reads or writes the set calls CompleteFileSet first, which finishes a
// journal a killed writer left; so a kill at any moment leaves the old set or the new one, never
// one file of each. Uncommitted temporaries are removed on destruction.
//
// The journal is one JSON document (names are JSON strings, so no file name can split a record):
//   {"format": "ccgs-file-set", "version": 2, "steps": [
//      {"rename": {"from": ".a.tmp-…", "to": "a.ply", "bytes": N, "checksum": "…"}},
//      {"remove": "a.field.json"}],
//    "checksum": "<ChecksumOf(steps.dump())>"}
// It is written 0600 beside the files it names and replayed only when it is a regular file of
// this user, its checksum holds, every name is a plain file name in its folder, and every rename
// matches the files (the temporary, or the target it already became, has the recorded size and
// checksum). Any other journal is reported and set aside (renamed .rejected-<pid>) untouched.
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

// Finishes the commit a journal describes, if one is there (a writer was killed mid-commit);
// sets a journal that does not match aside with a warning.
void CompleteFileSet(const std::filesystem::path& journal);

// Creates `dir` (and parents); throws naming the folder when it cannot be created or written.
void EnsureWritableDirectory(const std::filesystem::path& dir);

}  // namespace ccgs::core
