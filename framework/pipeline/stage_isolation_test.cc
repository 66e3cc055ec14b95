#include "framework/pipeline/stage_isolation.h"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "framework/core/check.h"
#include "framework/core/crash_report.h"
#include "framework/core/log.h"
#include "framework/core/parallel_for.h"
#include "tests/support/error_of.h"

using namespace ccgs;
namespace fs = std::filesystem;

namespace {

// TMPDIR pointed at a folder of the test's own while it lives, to see what an isolated run leaves.
class OwnTempDir {
 public:
  OwnTempDir() {
    path_ = fs::temp_directory_path() / ("ccgs_isolation_test_" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
    if (const char* old = std::getenv("TMPDIR")) previous_ = old;
    ::setenv("TMPDIR", path_.c_str(), 1);
  }
  ~OwnTempDir() {
    if (previous_) {
      ::setenv("TMPDIR", previous_->c_str(), 1);
    } else {
      ::unsetenv("TMPDIR");
    }
    fs::remove_all(path_);
  }
  const fs::path& path() const { return path_; }
  std::size_t entries() const { return std::distance(fs::directory_iterator(path_), fs::directory_iterator()); }

 private:
  fs::path path_;
  std::optional<std::string> previous_;
};

using test::ErrorOf;

int g_touched_by_child = 0;

}  // namespace

TEST(StageIsolation, OutputsAndProgressComeBackAndTheChildsMemoryStaysItsOwn) {
  OwnTempDir tmp;
  std::vector<std::pair<std::string, std::int64_t>> events;
  const sdk::ProgressCallback progress = [&](const sdk::ProgressEvent& e) {
    events.push_back({e.step, e.done});
    EXPECT_EQ(e.total, 10);
    EXPECT_EQ(e.figures, (sdk::Figures{{"loss", 1.0 / (e.done + 1)}}));
    return e.done < 4;  // stop after the fourth step
  };
  sdk::GaussianField field;
  sdk::StageSummary summary;
  pipeline::RunStage(true, "optimise", "org.example.optimizer", progress,
                     [&](const sdk::ProgressCallback& report) {
                       g_touched_by_child = 1;
                       std::int64_t done = 0;
                       while (done < 10) {
                         ++done;
                         if (!report({"optimise", done, 10, {{"loss", 1.0 / (done + 1)}}})) break;
                       }
                       field.means = {1.0f, 2.0f, 3.0f};
                       field.opacity_logits = {0.5f};
                       field.labels = {4};
                       // What the private folder looks like from inside: one entry, the child's own.
                       const auto folder = *fs::directory_iterator(fs::temp_directory_path());
                       struct stat st {};
                       ::stat(folder.path().c_str(), &st);
                       summary = {folder.path().filename().string(),
                                  {{"steps", double(done)}, {"mode", double(st.st_mode & 0777)}, {"pid", double(::getpid())}},
                                  done < 10};
                     },
                     &field, &summary);
  EXPECT_EQ(events, (std::vector<std::pair<std::string, std::int64_t>>{
                        {"optimise", 1}, {"optimise", 2}, {"optimise", 3}, {"optimise", 4}}));
  EXPECT_EQ(field.means, (std::vector<float>{1.0f, 2.0f, 3.0f}));
  EXPECT_EQ(field.labels, (std::vector<sdk::label_t>{4}));
  ASSERT_EQ(summary.figures.size(), 3u);
  EXPECT_EQ(summary.figures[0].second, 4.0);    // the stop request reached the child
  EXPECT_EQ(summary.figures[1].second, 0700);   // a private folder
  EXPECT_NE(summary.figures[2].second, double(::getpid()));  // ran in another process
  EXPECT_TRUE(summary.stopped_early);
  EXPECT_EQ(summary.brief.rfind("ccgs-optimise-", 0), 0u) << summary.brief;
  EXPECT_EQ(g_touched_by_child, 0);  // the child's writes (and leaks) stay in the child
  EXPECT_EQ(tmp.entries(), 0u);      // the folder is removed
}

TEST(StageIsolation, InProcessRunsTheWorkHere) {
  std::vector<sdk::MaskSet> masks;
  int calls = 0;
  pipeline::RunStage(false, "segment", "org.example.segmenter", nullptr,
                     [&](const sdk::ProgressCallback& report) {
                       ++calls;
                       EXPECT_TRUE(sdk::ReportProgress(report, {"segment", 1, 1, {}}));
                       masks.resize(3);
                     },
                     &masks);
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(masks.size(), 3u);
}

TEST(StageIsolation, AnExceptionInTheChildIsRethrownAsTheSameTypeAndMessage) {
  OwnTempDir tmp;
  std::vector<sdk::Pointmap> maps;
  try {
    pipeline::RunStage(true, "pointmap", "org.example.pointmap", nullptr,
                       [&](const sdk::ProgressCallback&) { throw InputError("scene/depth_2.png: cannot read"); }, &maps);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "scene/depth_2.png: cannot read");
  }
  try {
    pipeline::RunStage(true, "pointmap", "org.example.pointmap", nullptr,
                       [&](const sdk::ProgressCallback&) {
                         maps.resize(2);
                         CCGS_THROW("pointmap stage (org.example.pointmap) failed: out of range");
                       },
                       &maps);
    FAIL() << "no exception";
  } catch (const InputError&) {
    FAIL() << "an Error came back as an InputError";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "pointmap stage (org.example.pointmap) failed: out of range");
  }
  EXPECT_TRUE(maps.empty());  // nothing was read back
  EXPECT_EQ(ErrorOf([&] {
              pipeline::RunStage(true, "pointmap", "org.example.pointmap", nullptr,
                                 [&](const sdk::ProgressCallback&) { throw 42; }, &maps);
            }),
            "pointmap stage threw a non-standard exception in its isolated process");
  EXPECT_EQ(tmp.entries(), 0u);
}

TEST(StageIsolation, ACrashOrAnExitInTheChildIsAnErrorAndTheHostLivesOn) {
  OwnTempDir tmp;
  sdk::AssociationResult association;
  auto run = [&](const std::function<void()>& what) {
    return ErrorOf([&] {
      pipeline::RunStage(true, "associate", "org.example.associator", nullptr,
                         [&](const sdk::ProgressCallback&) {
                           const rlimit no_core{0, 0};  // a crash on purpose leaves no core file
                           ::setrlimit(RLIMIT_CORE, &no_core);
                           what();
                         },
                         &association);
    });
  };
  // Inside the crash scope, as a stage runs: the handler prints its line, then the signal ends the child.
  EXPECT_EQ(run([] {
              core::StageCrashScope scope("associate", "org.example.associator");
              std::raise(SIGSEGV);
            }),
            "associate stage (org.example.associator) crashed (SIGSEGV) in its isolated process");
  EXPECT_EQ(run([] { std::abort(); }), "associate stage (org.example.associator) crashed (SIGABRT) in its isolated process");
  EXPECT_EQ(run([] { std::raise(SIGKILL); }),
            "associate stage (org.example.associator) crashed (SIGKILL) in its isolated process");
  // A SIGFPE is taken by the crash scope as a stage runs (outside one, a sanitizer build's own
  // handler would report it and exit instead).
  EXPECT_EQ(run([] {
              core::StageCrashScope scope("associate", "org.example.associator");
              std::raise(SIGFPE);
            }),
            "associate stage (org.example.associator) crashed (SIGFPE) in its isolated process");
  EXPECT_EQ(run([] { std::_Exit(3); }),
            "associate stage (org.example.associator): its isolated process ended with exit status 3 before handing "
            "back its outputs");
  EXPECT_EQ(run([] { ::_exit(0); }),
            "associate stage (org.example.associator): its isolated process ended (exit status 0) without writing its "
            "outputs");
  EXPECT_EQ(tmp.entries(), 0u);
}

// In an AddressSanitizer build the new worker threads of a child forked from a process with
// running threads do not always start (seen with GCC 12's runtime, in about half of the runs
// after other tests forked); the loop then completes on the calling thread, and only that is
// checked there. Release builds check that the child's own workers take part.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kChildWorkersStartReliably = false;
#else
constexpr bool kChildWorkersStartReliably = true;
#endif

TEST(StageIsolation, TheChildRunsParallelLoopsAfterTheHostsPoolStarted) {
  const int threads_before = core::ThreadCount();
  core::SetThreadCount(4);
  std::atomic<std::int64_t> here{0};
  core::ParallelFor(1000, [&](std::int64_t i) { here += i; });  // the host's pool is running
  ASSERT_EQ(here.load(), 999 * 1000 / 2);
  sdk::StageSummary summary;
  pipeline::RunStage(true, "optimise", "org.example.optimizer", nullptr,
                     [&](const sdk::ProgressCallback&) {
                       std::atomic<std::int64_t> sum{0};
                       std::mutex mutex;
                       std::set<std::thread::id> threads;
                       // Each item waits (up to 5 s, so a loaded machine cannot make the test
                       // flaky) until a second thread has taken an item: with workers of its own
                       // the child gets there at once; without, only the calling thread runs.
                       const auto start = std::chrono::steady_clock::now();
                       const auto distinct = [&] {
                         std::lock_guard lock(mutex);
                         return threads.size();
                       };
                       core::ParallelFor(64, [&](std::int64_t i) {
                         sum += i;
                         {
                           std::lock_guard lock(mutex);
                           threads.insert(std::this_thread::get_id());
                         }
                         while (kChildWorkersStartReliably && distinct() < 2 &&
                                std::chrono::steady_clock::now() - start < std::chrono::seconds(5))
                           std::this_thread::sleep_for(std::chrono::milliseconds(1));
                       });
                       summary.figures = {{"sum", double(sum.load())}, {"threads", double(threads.size())}};
                     },
                     &summary);
  ASSERT_EQ(summary.figures.size(), 2u);
  EXPECT_EQ(summary.figures[0].second, 63 * 64 / 2);
  if (kChildWorkersStartReliably) EXPECT_GT(summary.figures[1].second, 1.0);  // the child's own workers took part
  core::SetThreadCount(threads_before);
}

TEST(StageIsolation, TheChildsLogLinesReachTheHostsLogInOrderWithItsProgress) {
  std::vector<std::string> seen;
  const core::LogSink previous = core::SetLogSink([&](core::LogLevel level, const std::string& line) {
    seen.push_back((level == core::LogLevel::kWarning ? "warning " : level == core::LogLevel::kInfo ? "info " : "error ") +
                   line);
  });
  sdk::StageSummary summary;
  pipeline::RunStage(true, "segment", "org.example.segmenter",
                     [&](const sdk::ProgressEvent& e) { return seen.push_back("progress " + std::to_string(e.done)), true; },
                     [&](const sdk::ProgressCallback& report) {
                       CCGS_INFO("loading the model");
                       report({"segment", 1, 2, {}});
                       CCGS_WARN("frame 1: 3 masks dropped");
                       report({"segment", 2, 2, {}});
                       core::Log(core::LogLevel::kError, "done badly");
                       CCGS_INFO(std::string(3 << 20, 'x'));  // a 3 MiB line arrives cut to 64 KiB
                     },
                     &summary);
  core::SetLogSink(previous);
  ASSERT_EQ(seen.size(), 6u);
  EXPECT_EQ(seen.back(), "info " + std::string(64 * 1024, 'x') + " [cut]");
  seen.pop_back();
  EXPECT_EQ(seen, (std::vector<std::string>{"info loading the model", "progress 1", "warning frame 1: 3 masks dropped",
                                            "progress 2", "error done badly"}));
}

// A host that ignores SIGCHLD has its children reaped for it: the outputs still come back, and a
// child that left none is still an error.
TEST(StageIsolation, AHostThatIgnoresSigchldStillGetsTheOutputs) {
  OwnTempDir tmp;
  struct sigaction ignore {}, previous {};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  ::sigaction(SIGCHLD, &ignore, &previous);
  std::vector<sdk::MaskSet> masks;
  pipeline::RunStage(true, "segment", "org.example.segmenter", nullptr,
                     [&](const sdk::ProgressCallback&) { masks.resize(2), masks[1].frame = 5; }, &masks);
  const std::string error = ErrorOf([&] {
    pipeline::RunStage(true, "segment", "org.example.segmenter", nullptr,
                       [&](const sdk::ProgressCallback&) { ::_exit(0); }, &masks);
  });
  ::sigaction(SIGCHLD, &previous, nullptr);
  ASSERT_EQ(masks.size(), 2u);
  EXPECT_EQ(masks[1].frame, 5);
  EXPECT_EQ(error,
            "segment stage (org.example.segmenter): its isolated process ended (its exit status unknown) without "
            "writing its outputs");
  EXPECT_EQ(tmp.entries(), 0u);
}
