#include "framework/core/log.h"

#include <cstdio>
#include <mutex>

namespace ccgs::core {
namespace {
std::mutex g_log_mutex;
LogSink g_sink;
bool g_quiet = false;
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
