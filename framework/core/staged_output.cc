#include "framework/core/staged_output.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <utility>
#include <vector>
#include <system_error>

#include "framework/core/check.h"
#include "framework/core/crash_report.h"
#include "framework/core/log.h"

namespace ccgs::core {
namespace fs = std::filesystem;
namespace {

// Staging folder -> output folder as given, for every staged output of this process (kept after
// the output is gone: the message of its failure is printed later).
std::mutex g_names_mutex;
std::vector<std::pair<std::string, std::string>> g_staging_names;

void RememberStagingName(const fs::path& staging, const fs::path& target) {
  std::lock_guard lock(g_names_mutex);
  g_staging_names.emplace_back(staging.string(), target.string());
}

std::string ErrnoText() { return std::strerror(errno); }

// The pid a lock file records ("" when unreadable).
std::string LockHolder(int fd) {
  char buffer[32] = {};
  const ssize_t n = ::pread(fd, buffer, sizeof buffer - 1, 0);
  std::string text = n > 0 ? std::string(buffer, static_cast<std::size_t>(n)) : "";
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return text;
}

// Takes an exclusive flock on `path`, creating it. A writer that finds it taken fails at once.
// The file is removed on release, so after locking we check that the name still refers to the
// file we locked (a releasing writer may have unlinked it between our open and our flock).
int LockFile(const fs::path& path, const fs::path& target) {
  for (;;) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    CCGS_CHECK_INPUT(fd >= 0, target.string() << ": cannot create the lock file " << path.string() << ": "
                                              << ErrnoText());
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int error = errno;
      const std::string holder = LockHolder(fd);
      ::close(fd);
      CCGS_CHECK_INPUT(error != EWOULDBLOCK,
                       target.string() << ": another ccgs process"
                                       << (holder.empty() ? std::string() : " (pid " + holder + ")")
                                       << " is writing this output; wait for it to finish or choose another output");
      CCGS_THROW(target.string() << ": cannot lock " << path.string() << ": " << std::strerror(error));
    }
    struct stat held {}, named {};
    if (::fstat(fd, &held) == 0 && ::stat(path.c_str(), &named) == 0 && held.st_ino == named.st_ino &&
        held.st_dev == named.st_dev) {
      const std::string pid = std::to_string(::getpid()) + "\n";
      if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
        CCGS_WARN(path.string() << ": cannot record this process's pid in the lock file: " << ErrnoText());
      }
      return fd;
    }
    ::close(fd);
  }
}

// "PID" from ".NAME.staging-PID"; "" when `file` is not such a name.
std::string LeftoverPid(const std::string& file, const std::string& prefix) {
  if (file.rfind(prefix, 0) != 0) return "";
  return file.substr(prefix.size());
}

}  // namespace

bool IsGeneratedDataset(const fs::path& path) {
  std::error_code ec;
  if (fs::exists(path / StagedOutput::kDatasetMarkerName, ec)) return true;
  std::ifstream marker(path / StagedOutput::kMarkerName);
  std::string line;
  return marker && std::getline(marker, line) && line == "written by ccgs generate";
}

bool IsReplaceableOutput(const fs::path& path, StagedOutput::Contents contents) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) return true;
  if (!fs::is_directory(status)) return false;
  if (fs::is_empty(path, ec) && !ec) return true;
  if (contents == StagedOutput::Contents::kDataset) return IsGeneratedDataset(path);
  return fs::exists(path / StagedOutput::kMarkerName, ec) && !IsGeneratedDataset(path);
}

StagedOutput::StagedOutput(const fs::path& target, const std::string& command, Contents contents)
    : target_(target), contents_(contents) {
  CCGS_CHECK_INPUT(!target.empty(), "the output folder name is empty");
  fs::path absolute = fs::absolute(target).lexically_normal();
  if (!absolute.has_filename()) absolute = absolute.parent_path();  // "out/" names "out"
  std::error_code ec;
  // A symbolic link to a folder: replace the folder it points to, keep the link.
  if (fs::is_symlink(absolute, ec)) absolute = fs::weakly_canonical(absolute, ec);
  resolved_ = absolute;
  const fs::path parent = resolved_.parent_path();
  CCGS_CHECK_INPUT(resolved_ != parent, target.string() << ": cannot write an output over the root folder");

  fs::create_directories(parent, ec);
  CCGS_CHECK_INPUT(!ec && fs::is_directory(parent), target.string() << ": cannot create the folder " << parent.string()
                                                                    << (ec ? ": " + ec.message() : ""));
  CCGS_CHECK_INPUT(::access(parent.c_str(), W_OK) == 0,
                   target.string() << ": the folder " << parent.string() << " is not writable");

  const std::string name = resolved_.filename().string();
  lock_path_ = parent / ("." + name + ".lock");
  lock_fd_ = LockFile(lock_path_, target);
  try {
    CleanUpAfterKilledWriters();
    const fs::file_status status = fs::status(resolved_, ec);
    CCGS_CHECK_INPUT(!fs::exists(status) || fs::is_directory(status),
                     target.string() << ": exists and is not a folder; choose another output folder");
    const bool dataset = contents_ == Contents::kDataset;
    CCGS_CHECK_INPUT(dataset || !IsGeneratedDataset(resolved_),
                     target.string() << ": the folder is a dataset written by ccgs generate, not a result a run may "
                                        "replace; choose another output folder");
    CCGS_CHECK_INPUT(!dataset || IsGeneratedDataset(resolved_) || !fs::exists(resolved_ / kMarkerName, ec),
                     target.string() << ": the folder holds a result ccgs wrote, not a dataset generate may replace; "
                                        "choose another output folder");
    CCGS_CHECK_INPUT(IsReplaceableOutput(resolved_, contents_),
                     target.string() << ": the folder exists, is not empty and was not written by ccgs (it has no "
                                     << (dataset ? kDatasetMarkerName : kMarkerName)
                                     << "); choose another output folder or remove it");
    staging_ = parent / ("." + name + ".staging-" + std::to_string(::getpid()));
    fs::create_directory(staging_, ec);
    RememberStagingName(staging_, target);
    CCGS_CHECK_INPUT(!ec, target.string() << ": cannot create the staging folder " << staging_.string() << ": "
                                          << ec.message());
    // A crash inside a plugin removes the staging folder and the lock like a failure would.
    RegisterCrashCleanup(staging_.string());
    RegisterCrashCleanup(lock_path_.string());
    std::ofstream marker(staging_ / (dataset ? kDatasetMarkerName : kMarkerName));
    marker << "written by ccgs " << command << "\n";
    CCGS_CHECK_INPUT(marker.good(), target.string() << ": cannot write into the staging folder " << staging_.string()
                                                    << " (disk full?)");
  } catch (...) {
    if (!staging_.empty()) fs::remove_all(staging_, ec);
    UnregisterCrashCleanup(staging_.string());
    UnregisterCrashCleanup(lock_path_.string());
    fs::remove(lock_path_, ec);
    ::close(lock_fd_);
    throw;
  }
}

std::string StagedOutput::InUserTerms(std::string message) {
  std::lock_guard lock(g_names_mutex);
  for (const auto& [staging, target] : g_staging_names) {
    for (std::size_t at = message.find(staging); at != std::string::npos; at = message.find(staging, at + target.size())) {
      message.replace(at, staging.size(), target);
    }
  }
  return message;
}

StagedOutput::~StagedOutput() {
  UnregisterCrashCleanup(staging_.string());
  UnregisterCrashCleanup(lock_path_.string());
  std::error_code ec;
  if (!done_ && !staging_.empty()) fs::remove_all(staging_, ec);
  if (lock_fd_ >= 0) {
    fs::remove(lock_path_, ec);  // removed while still held: see LockFile
    ::close(lock_fd_);
  }
}

void StagedOutput::CleanUpAfterKilledWriters() {
  const fs::path parent = resolved_.parent_path();
  const std::string name = resolved_.filename().string();
  const std::string staging_prefix = "." + name + ".staging-";
  const std::string previous_prefix = "." + name + ".previous-";
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(parent, ec)) {
    const std::string file = entry.path().filename().string();
    std::string pid = LeftoverPid(file, staging_prefix);
    if (pid.empty()) {
      pid = LeftoverPid(file, previous_prefix);
      if (pid.empty()) continue;
      // A writer killed between moving the old output aside and moving the new one in: the old
      // output is complete, so it goes back.
      if (!fs::exists(resolved_)) {
        std::error_code moved;
        fs::rename(entry.path(), resolved_, moved);
        if (!moved) {
          CCGS_WARN(target_.string() << ": restored the previous output, which a run killed while replacing it (pid "
                                     << pid << ") had moved aside");
          continue;
        }
      }
    }
    std::error_code removed;
    fs::remove_all(entry.path(), removed);
    if (removed) {
      CCGS_WARN(target_.string() << ": cannot remove " << entry.path().string() << ", left by an interrupted run (pid "
                                 << pid << "): " << removed.message());
    } else {
      CCGS_WARN(target_.string() << ": removed " << entry.path().filename().string()
                                 << ", left by an interrupted run (pid " << pid << ")");
    }
  }
}

void StagedOutput::PlaceStagingAt(const fs::path& destination) {
  CCGS_CHECK(!done_, target_.string() << ": the staged output was already placed");
  if (!fs::exists(fs::symlink_status(destination))) {
    std::error_code ec;
    fs::rename(staging_, destination, ec);
    CCGS_CHECK(!ec, destination.string() << ": cannot move the finished output into place: " << ec.message());
  } else if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, destination.c_str(), RENAME_EXCHANGE) == 0) {
    // One atomic swap: the new output has the name, the old one the staging name.
    std::error_code ec;
    fs::remove_all(staging_, ec);
  } else {
    // File systems without RENAME_EXCHANGE: move the old output aside first. A kill between the
    // two renames leaves the complete old output as .NAME.previous-PID, which the next writer
    // restores.
    CCGS_CHECK(errno == EINVAL || errno == ENOSYS || errno == ENOTSUP,
               destination.string() << ": cannot swap in the finished output: " << ErrnoText());
    const fs::path previous = destination.parent_path() /
                              ("." + destination.filename().string() + ".previous-" + std::to_string(::getpid()));
    std::error_code ec;
    fs::rename(destination, previous, ec);
    CCGS_CHECK(!ec, destination.string() << ": cannot move the previous output aside: " << ec.message());
    fs::rename(staging_, destination, ec);
    if (ec) {
      std::error_code restored;
      fs::rename(previous, destination, restored);
      CCGS_THROW(destination.string() << ": cannot move the finished output into place: " << ec.message());
    }
    fs::remove_all(previous, ec);
  }
  done_ = true;
  UnregisterCrashCleanup(staging_.string());
}

fs::path StagedOutput::FinalPathOf(const fs::path& staged) const {
  return (target_ / staged.lexically_relative(staging_)).lexically_normal();
}

void StagedOutput::Commit() { PlaceStagingAt(resolved_); }

fs::path StagedOutput::KeepAs(const fs::path& partial) {
  CCGS_CHECK_INPUT(IsReplaceableOutput(partial), partial.string() << ": exists and was not written by ccgs; the partial "
                                                                     "output stays in "
                                                                  << staging_.string());
  PlaceStagingAt(fs::absolute(partial).lexically_normal());
  return partial;
}

}  // namespace ccgs::core
