#include "framework/pipeline/stage_isolation.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <optional>

#include "framework/core/check.h"
#include "framework/core/crash_report.h"
#include "framework/core/log.h"

namespace ccgs::pipeline {
namespace fs = std::filesystem;
namespace {

std::string Errno() { return std::strerror(errno); }

// The private folder of one isolated run (mode 0700, as mkdtemp makes it), removed with all in it.
class PrivateFolder {
 public:
  explicit PrivateFolder(const std::string& stage) {
    std::error_code error;
    fs::path base = fs::temp_directory_path(error);
    if (error) base = "/tmp";
    std::string pattern = (base / ("ccgs-" + stage + "-XXXXXX")).string();
    CCGS_CHECK(::mkdtemp(pattern.data()) != nullptr,
               stage << " stage: cannot create a private folder in " << base.string() << " for its isolated process: "
                     << Errno());
    path_ = pattern;
  }
  ~PrivateFolder() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  PrivateFolder(const PrivateFolder&) = delete;
  PrivateFolder& operator=(const PrivateFolder&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

bool SendAll(int fd, const void* data, std::size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::send(fd, p, size, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

// Exactly `size` bytes, or false at the end of the stream (or on an error).
bool ReceiveAll(int fd, void* data, std::size_t size) {
  char* p = static_cast<char*>(data);
  while (size > 0) {
    const ssize_t n = ::recv(fd, p, size, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

// What the child sends: a progress event, which the parent answers with one byte (1 = go on), or
// a log line, which it passes to its own log.
enum class Message : std::uint8_t { kProgress = 1, kLog = 2 };
// No message is longer: a child that corrupted its own memory cannot make the host allocate
// gigabytes. Log lines are cut to kMaxLogLine bytes before they are sent.
constexpr std::uint32_t kMaxMessageBytes = 1u << 20;
constexpr std::size_t kMaxLogLine = 64 * 1024;

bool SendMessage(int fd, Message type, const std::string& body) {
  const std::uint8_t t = static_cast<std::uint8_t>(type);
  const std::uint32_t length = static_cast<std::uint32_t>(body.size());
  return SendAll(fd, &t, 1) && SendAll(fd, &length, sizeof length) && SendAll(fd, body.data(), body.size());
}

std::string EncodeEvent(const sdk::ProgressEvent& event) {
  StageWriter w;
  w.String(event.step);
  w.I64(event.done);
  w.I64(event.total);
  w.U64(event.figures.size());
  for (const auto& [name, value] : event.figures) {
    w.String(name);
    w.F64(value);
  }
  return w.Take();
}

sdk::ProgressEvent DecodeEvent(std::string_view bytes, const std::string& stage) {
  StageReader r(bytes, stage);
  sdk::ProgressEvent event;
  event.step = r.String();
  event.done = r.I64();
  event.total = r.I64();
  event.figures.resize(r.Count(16));
  for (auto& [name, value] : event.figures) {
    name = r.String();
    value = r.F64();
  }
  r.ExpectEnd();
  return event;
}

void WriteFile(const fs::path& path, const std::string& bytes) {
  const fs::path part = path.string() + ".part";
  const int fd = ::open(part.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  CCGS_CHECK(fd >= 0, part.string() << ": cannot create: " << Errno());
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = Errno();
      ::close(fd);
      CCGS_THROW(part.string() << ": cannot write: " << why);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  CCGS_CHECK(::close(fd) == 0, part.string() << ": cannot write: " << Errno());
  CCGS_CHECK(::rename(part.c_str(), path.c_str()) == 0, path.string() << ": cannot write: " << Errno());
}

std::optional<std::string> ReadFile(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  std::string bytes;
  struct stat st {};
  if (::fstat(fd, &st) == 0 && st.st_size > 0) bytes.reserve(static_cast<std::size_t>(st.st_size));
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    bytes.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return bytes;
}

// The child's side: the work, then its outputs or its error in the file; never returns.
[[noreturn]] void RunChild(const std::string& stage, const StageWork& work, const std::function<void(StageWriter&)>& save,
                           int channel, const fs::path& file) {
  // What the parent registered is the parent's to remove (its staging folder, its lock), and a
  // crash should end this process by the signal, for the parent to name.
  core::ForgetCrashCleanups();
  core::EndCrashesBySignal();
  std::mutex channel_mutex;  // a plugin may report (and log) from several threads
  bool parent_gone = false;
  const sdk::ProgressCallback forward = [&](const sdk::ProgressEvent& event) {
    std::lock_guard lock(channel_mutex);
    if (parent_gone) return false;
    char answer = 0;
    if (!SendMessage(channel, Message::kProgress, EncodeEvent(event)) || !ReceiveAll(channel, &answer, 1)) {
      parent_gone = true;  // no one to report to: stop as soon as the stage can
      return false;
    }
    return answer == 1;
  };
  // Log lines go to the parent's log (its sink, its quiet setting), in order with the progress.
  core::SetLogSink([&](core::LogLevel level, const std::string& line) {
    std::lock_guard lock(channel_mutex);
    if (parent_gone) return;
    StageWriter w;
    w.U8(static_cast<std::uint8_t>(level));
    w.String(line.size() > kMaxLogLine ? line.substr(0, kMaxLogLine) + " [cut]" : line);
    if (!SendMessage(channel, Message::kLog, w.bytes())) parent_gone = true;
  });
  int code = 0;
  try {
    work(forward);
    StageWriter w;
    save(w);
    WriteFile(file, EncodeStageFile(stage, StagePayload::kOutputs, w.bytes()));
  } catch (...) {
    StageWriter w;
    try {
      throw;
    } catch (const InputError& e) {
      w.Bool(true);
      w.String(e.what());
    } catch (const std::exception& e) {
      w.Bool(false);
      w.String(e.what());
    } catch (...) {
      w.Bool(false);
      w.String(stage + " stage threw a non-standard exception in its isolated process");
    }
    try {
      WriteFile(file, EncodeStageFile(stage, StagePayload::kError, w.bytes()));
    } catch (...) {
      code = 2;
    }
  }
  std::fflush(nullptr);
  std::cout.flush();
  std::cerr.flush();
  ::_exit(code);
}

// Kills and reaps the child unless it was waited for: an exception in the parent (a progress
// callback that throws) leaves no process behind.
class Child {
 public:
  explicit Child(pid_t pid) : pid_(pid) {}
  ~Child() {
    if (reaped_) return;
    ::kill(pid_, SIGKILL);
    Wait();
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  // Reaps the child if it has ended (or blocks until it does); true once reaped.
  bool Poll(bool block) {
    if (reaped_) return true;
    for (;;) {
      const pid_t r = ::waitpid(pid_, &status_, block ? 0 : WNOHANG);
      if (r < 0 && errno == EINTR) continue;
      if (r == pid_ || r < 0) reaped_ = true;  // r < 0: not ours to wait for any more (ECHILD)
      if (r < 0) status_ = -1;
      return reaped_;
    }
  }
  void Wait() { Poll(true); }
  int status() const { return status_; }

 private:
  pid_t pid_;
  int status_ = 0;
  bool reaped_ = false;
};

}  // namespace

void RunIsolated(const std::string& stage, const std::string& plugin, const sdk::ProgressCallback& progress,
                 const StageWork& work, const std::function<void(StageWriter&)>& save,
                 const std::function<void(StageReader&)>& load) {
  const std::string who = stage + " stage (" + plugin + ")";
  const PrivateFolder folder(stage);
  const fs::path file = folder.path() / "outputs";
  int channel[2];
  CCGS_CHECK(::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, channel) == 0,
             who << ": cannot open a channel to its isolated process: " << Errno());
  // What is buffered now would otherwise be written twice, once by each process.
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) {
    const std::string why = Errno();
    ::close(channel[0]);
    ::close(channel[1]);
    CCGS_THROW(who << ": cannot start its isolated process: " << why);
  }
  if (pid == 0) {
    ::close(channel[0]);
    RunChild(stage, work, save, channel[1], file);
  }
  ::close(channel[1]);
  struct Channel {
    int fd;
    ~Channel() { ::close(fd); }
  } parent_end{channel[0]};
  Child child(pid);

  // Progress, answered one event at a time, until the child closes its end (it has ended). A
  // child that handed its end to a process of its own still ends: then its exit ends the loop.
  for (;;) {
    pollfd ready{parent_end.fd, POLLIN, 0};
    const int n = ::poll(&ready, 1, 200);
    if (n < 0 && errno == EINTR) continue;
    if (n == 0) {
      if (child.Poll(false)) break;
      continue;
    }
    std::uint8_t type = 0;
    std::uint32_t length = 0;
    if (n < 0 || !ReceiveAll(parent_end.fd, &type, 1) || !ReceiveAll(parent_end.fd, &length, sizeof length)) break;
    CCGS_CHECK(length <= kMaxMessageBytes, who << ": its isolated process sent a message of " << length
                                               << " bytes (at most " << kMaxMessageBytes << ")");
    std::string message(length, '\0');
    if (!ReceiveAll(parent_end.fd, message.data(), length)) break;
    if (type == static_cast<std::uint8_t>(Message::kLog)) {
      StageReader r(message, stage);
      const std::uint8_t level = r.U8();
      const std::string line = r.String();
      r.ExpectEnd();
      if (level > static_cast<std::uint8_t>(core::LogLevel::kError)) r.Corrupt("a log level of " + std::to_string(level));
      core::Log(static_cast<core::LogLevel>(level), line);
      continue;
    }
    if (type != static_cast<std::uint8_t>(Message::kProgress)) {
      CCGS_THROW(who << ": its isolated process sent a message of unknown type " << int(type));
    }
    const bool go_on = sdk::ReportProgress(progress, DecodeEvent(message, stage));
    const char answer = go_on ? 1 : 0;
    SendAll(parent_end.fd, &answer, 1);  // a child that has just crashed reads no answer
  }
  child.Wait();
  const int status = child.status();
  // -1: the status is lost (a host that ignores SIGCHLD has its children reaped for it); the
  // file alone then says how the child ended.
  const bool known = status != -1;
  if (known && WIFSIGNALED(status)) {
    CCGS_THROW(who << " crashed (" << core::FatalSignalName(WTERMSIG(status)) << ") in its isolated process");
  }
  CCGS_CHECK(!known || (WIFEXITED(status) && WEXITSTATUS(status) == 0),
             who << ": its isolated process ended with exit status " << WEXITSTATUS(status)
                 << " before handing back its outputs");
  const std::optional<std::string> bytes = ReadFile(file);
  CCGS_CHECK(bytes, who << ": its isolated process ended " << (known ? "(exit status 0)" : "(its exit status unknown)")
                        << " without writing its outputs");
  LoadStageFile(*bytes, stage, load);
}

}  // namespace ccgs::pipeline
