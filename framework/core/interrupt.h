// Ctrl-C (SIGINT) and SIGTERM as a request to stop: while an InterruptScope is alive the signal
// only sets a flag, which long loops poll (a stage stops early) and which commands turn into
// core::Interrupted before they commit any output. A second signal ends the process at once.
#pragma once

#include "framework/core/check.h"

namespace ccgs::core {

// Thrown when a command stops because of a signal; the tool exits with 128 + signal (130 for Ctrl-C).
class Interrupted : public Error {
 public:
  Interrupted(int signal, const std::string& message) : Error(message), signal_(signal) {}
  int signal() const { return signal_; }

 private:
  int signal_;
};

// Installs the flag-setting handlers for SIGINT and SIGTERM; restores the previous ones on exit.
class InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;
};

// The signal received since the innermost scope began (0 = none).
int InterruptSignal();
// Throws Interrupted(signal, what) when a signal arrived; the tool prints
// "interrupted by SIGINT: <what>".
void ThrowIfInterrupted(const std::string& what);
// "SIGINT", "SIGTERM".
const char* SignalName(int signal);

}  // namespace ccgs::core
