#include "framework/core/crash_report.h"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <memory>
#include <mutex>
#include <new>
#include <string>

namespace ccgs::core {
namespace {

constexpr int kSignals[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT};
constexpr std::size_t kSignalCount = sizeof kSignals / sizeof kSignals[0];

// What the handler prints: fixed buffers, written before the scope is active.
char g_label[512];
char g_frame[256];
volatile sig_atomic_t g_active = 0;
volatile sig_atomic_t g_end_by_signal = 0;
// Set by the first thread that enters the handler. Two workers that crash at once (a stack
// overflow in every chunk of a parallel loop) would otherwise interleave their lines byte by byte.
std::atomic<bool> g_reporting{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the handler needs a lock-free flag");
struct sigaction g_previous[kSignalCount];
std::mutex g_mutex;
int g_depth = 0;

const char* SignalName(int signal) {
  switch (signal) {
    case SIGSEGV: return "SIGSEGV";
    case SIGBUS: return "SIGBUS";
    case SIGFPE: return "SIGFPE";
    case SIGILL: return "SIGILL";
    case SIGABRT: return "SIGABRT";
    default: return "a fatal signal";
  }
}

void Write(const char* text) {
  std::size_t left = std::strlen(text);
  while (left > 0) {
    const ssize_t n = ::write(STDERR_FILENO, text, left);
    if (n <= 0) return;
    text += n;
    left -= static_cast<std::size_t>(n);
  }
}

// Registered cleanup paths: fixed slots, each valid while its flag is set.
constexpr int kCleanupSlots = 8;
char g_cleanup[kCleanupSlots][1024];
volatile sig_atomic_t g_cleanup_used[kCleanupSlots] = {};

struct LinuxDirent64 {
  std::uint64_t d_ino;
  std::int64_t d_off;
  unsigned short d_reclen;
  unsigned char d_type;
  char d_name[];
};

// Removes `name` under the folder `dir_fd` (a file, or a folder and everything in it), with
// system calls only. Depth-limited: a staging folder is shallow.
void RemoveAt(int dir_fd, const char* name, int depth) {
  if (::unlinkat(dir_fd, name, 0) == 0 || depth > 16) return;
  const int fd = ::openat(dir_fd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return;
  alignas(8) char buffer[4096];
  for (;;) {
    const long n = ::syscall(SYS_getdents64, fd, buffer, sizeof buffer);
    if (n <= 0) break;
    bool removed_any = false;
    for (long at = 0; at < n;) {
      const auto* entry = reinterpret_cast<const LinuxDirent64*>(buffer + at);
      at += entry->d_reclen;
      if (std::strcmp(entry->d_name, ".") == 0 || std::strcmp(entry->d_name, "..") == 0) continue;
      RemoveAt(fd, entry->d_name, depth + 1);
      removed_any = true;
    }
    if (removed_any) ::lseek(fd, 0, SEEK_SET);  // the listing changed under us: read it again
  }
  ::close(fd);
  ::unlinkat(dir_fd, name, AT_REMOVEDIR);
}

void RunCleanups() {
  for (int i = 0; i < kCleanupSlots; ++i) {
    if (g_cleanup_used[i]) RemoveAt(AT_FDCWD, g_cleanup[i], 0);
  }
}

void OnFatalSignal(int signal) {
  if (g_reporting.exchange(true)) {
    // Another thread is reporting and ends the process; this one waits for that.
    for (;;) ::pause();
  }
  if (g_active) {
    Write("error: ");
    Write(g_label);
    Write(" crashed (");
    Write(SignalName(signal));
    Write(")");
    if (g_frame[0] != '\0') {
      Write(" ");
      Write(g_frame);
    }
    Write("\n");
    RunCleanups();
  }
  if (g_end_by_signal) {
    // The default action, delivered now: the signal is blocked while its handler runs.
    struct sigaction fallback {};
    fallback.sa_handler = SIG_DFL;
    sigemptyset(&fallback.sa_mask);
    ::sigaction(signal, &fallback, nullptr);
    sigset_t unblock;
    sigemptyset(&unblock);
    sigaddset(&unblock, signal);
    ::pthread_sigmask(SIG_UNBLOCK, &unblock, nullptr);
    ::raise(signal);
  }
  ::_exit(128 + signal);
}

void Copy(char* to, std::size_t size, const std::string& from) {
  const std::size_t n = std::min(size - 1, from.size());
  std::memcpy(to, from.data(), n);
  to[n] = '\0';
}

}  // namespace

namespace {

// A thread's alternate signal stack, on the heap: a static thread_local array would be part of the
// static TLS block that every thread of the process gets zeroed at its start (64 KiB for each of
// the tens of thousands of short threads Open3D's Poisson reconstruction starts). Disabled and
// freed when the thread ends.
class AlternateStack {
 public:
  static constexpr std::size_t kSize = 64 * 1024;
  void Install() {
    memory_.reset(new (std::align_val_t(16)) char[kSize]);  // sanitizers need an aligned alternate stack
    stack_t ss{};
    ss.ss_sp = memory_.get();
    ss.ss_size = kSize;
    if (::sigaltstack(&ss, nullptr) != 0) memory_.reset();
  }
  ~AlternateStack() {
    if (!memory_) return;
    stack_t ss{};
    ss.ss_flags = SS_DISABLE;
    ::sigaltstack(&ss, nullptr);
  }

 private:
  struct AlignedDelete {
    void operator()(char* p) const { ::operator delete[](p, std::align_val_t(16)); }
  };
  std::unique_ptr<char[], AlignedDelete> memory_;
};

}  // namespace

// An alternate stack, so that a stack overflow in the plugin still gets its line.
void PrepareThreadForCrashReports() {
  static thread_local bool done = false;
  if (done) return;
  done = true;
  // A thread that has an alternate stack keeps it: the sanitizers' runtimes give every thread
  // one and unmap it themselves when the thread ends (a replaced one makes that unmap fail).
  stack_t current{};
  if (::sigaltstack(nullptr, &current) == 0 && !(current.ss_flags & SS_DISABLE) && current.ss_size >= 32 * 1024) return;
  static thread_local AlternateStack stack;
  stack.Install();
}

StageCrashScope::StageCrashScope(const char* stage, const std::string& plugin) {
  std::lock_guard lock(g_mutex);
  g_active = 0;
  Copy(g_label, sizeof g_label, std::string(stage) + " stage (" + plugin + ")");
  g_frame[0] = '\0';
  if (g_depth++ == 0) {
    PrepareThreadForCrashReports();
    struct sigaction action {};
    action.sa_handler = OnFatalSignal;
    action.sa_flags = SA_ONSTACK;
    sigemptyset(&action.sa_mask);
    for (std::size_t i = 0; i < kSignalCount; ++i) ::sigaction(kSignals[i], &action, &g_previous[i]);
  }
  g_active = 1;
}

StageCrashScope::~StageCrashScope() {
  std::lock_guard lock(g_mutex);
  g_active = 0;
  if (--g_depth == 0) {
    for (std::size_t i = 0; i < kSignalCount; ++i) ::sigaction(kSignals[i], &g_previous[i], nullptr);
  }
}

void RegisterCrashCleanup(const std::string& path) {
  std::lock_guard lock(g_mutex);
  if (path.size() >= sizeof g_cleanup[0]) return;
  for (int i = 0; i < kCleanupSlots; ++i) {
    if (g_cleanup_used[i]) continue;
    Copy(g_cleanup[i], sizeof g_cleanup[i], path);
    g_cleanup_used[i] = 1;
    return;
  }
}

void UnregisterCrashCleanup(const std::string& path) {
  std::lock_guard lock(g_mutex);
  for (int i = 0; i < kCleanupSlots; ++i) {
    if (g_cleanup_used[i] && path == g_cleanup[i]) {
      g_cleanup_used[i] = 0;
      return;
    }
  }
}

void ForgetCrashCleanups() {
  std::lock_guard lock(g_mutex);
  for (int i = 0; i < kCleanupSlots; ++i) g_cleanup_used[i] = 0;
}

void EndCrashesBySignal() { g_end_by_signal = 1; }

std::string FatalSignalName(int signal) {
  if (const char* abbreviation = ::sigabbrev_np(signal)) return std::string("SIG") + abbreviation;
  return "signal " + std::to_string(signal);
}

void StageCrashScope::SetWhere(const std::string& where) {
  // Cleared first, so a signal during the copy prints no half-written text.
  g_frame[0] = '\0';
  if (where.empty()) return;
  Copy(g_frame + 1, sizeof g_frame - 1, where.substr(1));
  std::atomic_signal_fence(std::memory_order_seq_cst);
  g_frame[0] = where[0];
}

}  // namespace ccgs::core
