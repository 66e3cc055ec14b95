#include "framework/core/atomic_file.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>

#include <atomic>
#include <fstream>
#include <sstream>
#include <system_error>

#include "framework/core/check.h"

namespace ccgs::core {
namespace fs = std::filesystem;

fs::path TemporaryPathFor(const fs::path& target) {
  static std::atomic<int> counter{0};
  const std::string name = "." + target.stem().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                           std::to_string(counter++) + target.extension().string();
  return target.parent_path() / name;
}

void WriteFileAtomically(const fs::path& target, const std::function<void(const fs::path&)>& write) {
  const fs::path parent = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  CCGS_CHECK_INPUT(fs::is_directory(parent), target.string() << ": output folder " << parent.string()
                                                             << " does not exist");
  const fs::path temporary = TemporaryPathFor(target);
  try {
    write(temporary);
    CCGS_CHECK(fs::exists(temporary), target.string() << ": the writer produced no file");
    std::error_code ec;
    fs::rename(temporary, target, ec);
    CCGS_CHECK(!ec, target.string() << ": cannot move the finished file into place: " << ec.message());
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
}

void WriteStreamAtomically(const fs::path& target, const std::function<void(std::ostream&)>& write,
                           bool binary) {
  WriteFileAtomically(target, [&](const fs::path& temporary) {
    std::ofstream out(temporary, binary ? std::ios::binary : std::ios::out);
    CCGS_CHECK_INPUT(out, target.string() << ": cannot open for writing");
    write(out);
    out.flush();
    CCGS_CHECK(out.good(), target.string() << ": write failed (disk full?)");
  });
}

AtomicFileSet::~AtomicFileSet() {
  if (committed_) return;
  std::error_code ignored;
  for (const auto& [temporary, target] : renames_) fs::remove(temporary, ignored);
}

fs::path AtomicFileSet::Stage(const fs::path& target) {
  CCGS_CHECK(target.parent_path() == journal_.parent_path(),
             target.string() << ": a file set lives in one folder (" << journal_.parent_path().string() << ")");
  renames_.emplace_back(TemporaryPathFor(target), target);
  return renames_.back().first;
}

void AtomicFileSet::Remove(const fs::path& target) { removals_.push_back(target); }

void AtomicFileSet::Commit() {
  for (const auto& [temporary, target] : renames_) {
    CCGS_CHECK(fs::exists(temporary), target.string() << ": the writer produced no file");
  }
  // One line per step, file names only (the journal sits in the set's folder).
  WriteStreamAtomically(journal_, [&](std::ostream& out) {
    for (const auto& [temporary, target] : renames_) {
      out << "rename\t" << temporary.filename().string() << "\t" << target.filename().string() << "\n";
    }
    for (const auto& target : removals_) out << "remove\t" << target.filename().string() << "\n";
  }, false);
  committed_ = true;
  CompleteFileSet(journal_);
}

int RemoveStaleTemporaries(const fs::path& target) {
  const fs::path dir = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  const std::string prefix = "." + target.stem().string() + ".tmp-";
  int removed = 0;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const long pid = std::strtol(name.c_str() + prefix.size(), nullptr, 10);
    // kill(pid, 0) fails with ESRCH when no such process exists: the writer is gone.
    if (pid <= 0 || ::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    std::error_code ignored;
    removed += fs::remove(entry.path(), ignored) ? 1 : 0;
  }
  return removed;
}

void CompleteFileSet(const fs::path& journal) {
  std::ifstream in(journal);
  if (!in) return;
  const fs::path dir = journal.parent_path();
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string step, a, b;
    std::getline(fields, step, '\t');
    std::getline(fields, a, '\t');
    std::getline(fields, b, '\t');
    // Names with a separator are not ours: a journal only ever names files beside it.
    if (a.empty() || a.find('/') != std::string::npos || b.find('/') != std::string::npos) continue;
    std::error_code ec;
    if (step == "rename" && !b.empty()) {
      // Idempotent: a temporary already moved is gone.
      if (fs::exists(dir / a)) fs::rename(dir / a, dir / b, ec);
      CCGS_CHECK(!ec, (dir / b).string() << ": cannot move the finished file into place: " << ec.message());
    } else if (step == "remove") {
      fs::remove(dir / a, ec);
    }
  }
  in.close();
  std::error_code ignored;
  fs::remove(journal, ignored);
}

void EnsureWritableDirectory(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  CCGS_CHECK_INPUT(!ec && fs::is_directory(dir),
                   dir.string() << ": cannot create output folder" << (ec ? ": " + ec.message() : ""));
  CCGS_CHECK_INPUT(::access(dir.c_str(), W_OK) == 0, dir.string() << ": output folder is not writable");
}

}  // namespace ccgs::core
