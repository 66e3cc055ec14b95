// Minimal logging for the framework: warnings and info lines to stderr, through one replaceable
// sink so tests (and host applications) can capture what the framework warns about.
#pragma once

#include <functional>
#include <sstream>
#include <string>

namespace ccgs::core {

enum class LogLevel { kInfo, kWarning, kError };

using LogSink = std::function<void(LogLevel, const std::string&)>;

// Replaces the sink (an empty function restores the default stderr sink). Returns the previous one.
LogSink SetLogSink(LogSink sink);
void Log(LogLevel level, const std::string& message);
// Silences kInfo lines on the default sink (warnings and errors still show).
void SetQuiet(bool quiet);

}  // namespace ccgs::core

#define CCGS_LOG(level, message)                                   \
  do {                                                             \
    std::ostringstream ccgs_log_stream_;                           \
    ccgs_log_stream_ << message;                                   \
    ::ccgs::core::Log(::ccgs::core::LogLevel::level, ccgs_log_stream_.str()); \
  } while (0)
#define CCGS_INFO(message) CCGS_LOG(kInfo, message)
#define CCGS_WARN(message) CCGS_LOG(kWarning, message)
