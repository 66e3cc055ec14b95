// A crash names what crashed. While a StageCrashScope lives, a fatal signal (SIGSEGV, SIGBUS,
// SIGFPE, SIGILL, SIGABRT) in any thread prints one line on stderr, written with write(2) alone
// (async-signal-safe):
//   error: segment stage (org.example.segmenter) crashed (SIGSEGV) on frame 3 (rgb_3)
// and ends the process with exit status 128 + the signal's number (what a shell shows for a
// process the signal killed), after removing the paths registered with RegisterCrashCleanup.
// Outside a scope the signals keep their previous handlers.
#pragma once

#include <string>

namespace ccgs::core {

class StageCrashScope {
 public:
  // "segment", "org.example.segmenter": the stage and the plugin whose code is about to run.
  StageCrashScope(const char* stage, const std::string& plugin);
  ~StageCrashScope();
  StageCrashScope(const StageCrashScope&) = delete;
  StageCrashScope& operator=(const StageCrashScope&) = delete;

  // Where in its work the stage is, appended to the line: "on frame 3 (rgb_3)", or "after 12 of
  // 100 frames" from a stage's progress; "" for nothing.
  static void SetWhere(const std::string& where);
};

// Gives the calling thread its own alternate signal stack (once per thread), so that a stack
// overflow on it still reaches the handler and prints its line. A StageCrashScope does this for
// the thread that opens it; the ParallelFor workers do it when they start.
void PrepareThreadForCrashReports();

// For a process forked to run one stage in isolation: after its line, a crash ends the process by
// the signal itself (its default action) rather than with exit status 128 + signal, so the parent
// waiting for it sees which signal it was.
void EndCrashesBySignal();

// "SIGSEGV", "SIGKILL", ...: the name of any signal, for a message about a process it ended.
std::string FatalSignalName(int signal);

// What a crash inside a stage leaves behind is removed before the process ends (a staging folder,
// a lock file; StagedOutput registers both), so a crashed run, like a failed one, leaves nothing
// half-written. The removal uses system calls only (async-signal-safe). At most 8 at a time.
void RegisterCrashCleanup(const std::string& path);
void UnregisterCrashCleanup(const std::string& path);
// Drops every registered path without removing it: a forked child must not remove what belongs to
// its parent, which cleans up after itself.
void ForgetCrashCleanups();

}  // namespace ccgs::core
