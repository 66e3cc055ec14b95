#include "framework/core/log.h"

#include <pthread.h>

#include <cstdio>
#include <mutex>

namespace ccgs::core {
namespace {
std::mutex g_log_mutex;
LogSink g_sink;
bool g_quiet = false;

// Held across fork(), so that a child (an isolated stage's process) never inherits it locked by
// a thread that does not exist there.
[[maybe_unused]] const bool g_fork_handlers = [] {
  ::pthread_atfork([] { g_log_mutex.lock(); }, [] { g_log_mutex.unlock(); }, [] { g_log_mutex.unlock(); });
  return true;
}();
}  // namespace

LogSink SetLogSink(LogSink sink) {
  std::lock_guard<std::mutex> lock(g_log_mutex);
  LogSink previous = std::move(g_sink);
  g_sink = std::move(sink);
  return previous;
}

void SetQuiet(bool quiet) {
  std::lock_guard<std::mutex> lock(g_log_mutex);
  g_quiet = quiet;
}

void Log(LogLevel level, const std::string& message) {
  std::lock_guard<std::mutex> lock(g_log_mutex);
  if (g_sink) {
    g_sink(level, message);
    return;
  }
  if (level == LogLevel::kInfo && g_quiet) return;
  const char* prefix = level == LogLevel::kWarning ? "warning: " : level == LogLevel::kError ? "error: " : "";
  std::fprintf(stderr, "%s%s\n", prefix, message.c_str());
}

}  // namespace ccgs::core
