// A run's output folder is one transaction: `ccgs run`, `ccgs generate` and `ccgs export` write
// into a staging folder and replace their output in one rename at the end. These tests run the
// tool as a user would and interrupt it: a rerun replaces the whole folder, a failed or
// interrupted run (SIGINT, SIGTERM) leaves the previous output untouched and exits 128 + signal,
// a second concurrent run fails at once naming the holder's pid, and a SIGKILL at any moment
// leaves either the old or the new complete output, after which the next run succeeds. A write
// that fails part-way (a full disk, shown here by a file size limit) leaves the previous output too,
// of `ccgs run`, `ccgs export` and `ccgs edit` alike.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "framework/scene/field_ply.h"
#include "framework/synth/generate.h"

namespace fs = std::filesystem;
using namespace ccgs;
using Clock = std::chrono::steady_clock;

namespace {

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// How a tool process will end: on its own (or by a signal it handles), or by a SIGKILL at a moment
// the test chooses.
enum class Ending { kOwn, kKilled };

// The environment of a tool the test will SIGKILL: in a sanitizer run (ASAN_OPTIONS set) without
// the leak check at exit, which a SIGKILL can interrupt half-way; the check's half-written
// complaint (for instance "Unable to get registers from thread N") would then read as a report.
// A killed process frees nothing, so there is no leak to find in it.
std::vector<std::string> EnvironmentFor(Ending ending) {
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e) env.emplace_back(*e);
  if (ending != Ending::kKilled) return env;
  for (auto& variable : env) {
    if (variable.rfind("ASAN_OPTIONS=", 0) == 0) variable += ":detect_leaks=0";
  }
  return env;
}

// The tool, started with fork/exec so the test can signal it; stdout and stderr go to files.
class Tool {
 public:
  // `max_file_bytes` > 0: no file the tool writes may grow beyond it (RLIMIT_FSIZE, with SIGXFSZ
  // ignored so the write fails with EFBIG as a write to a full disk fails with ENOSPC). Its stderr
  // then goes through a pipe, which the limit does not cover, so its message is read whole.
  Tool(const std::vector<std::string>& arguments, const fs::path& dir, Ending ending = Ending::kOwn,
       std::uint64_t max_file_bytes = 0)
      : out_(dir / "out.txt"), err_(dir / "err.txt") {
    // Everything the child needs is made before the fork: it only opens, duplicates and executes.
    std::vector<std::string> env_strings = EnvironmentFor(ending);
    std::vector<char*> envp;
    for (auto& v : env_strings) envp.push_back(v.data());
    envp.push_back(nullptr);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(CCGS_TOOL));
    for (const auto& a : arguments) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    int pipe_ends[2] = {-1, -1};
    if (max_file_bytes > 0 && ::pipe(pipe_ends) != 0) pipe_ends[0] = pipe_ends[1] = -1;
    pid_ = ::fork();
    if (pid_ == 0) {
      const int out = ::open(out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err = pipe_ends[1] >= 0 ? pipe_ends[1] : ::open(err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(out, 1);
      ::dup2(err, 2);
      if (pipe_ends[0] >= 0) ::close(pipe_ends[0]);
      if (max_file_bytes > 0) {
        ::signal(SIGXFSZ, SIG_IGN);
        const rlimit limit{max_file_bytes, max_file_bytes};
        ::setrlimit(RLIMIT_FSIZE, &limit);
      }
      ::execve(CCGS_TOOL, argv.data(), envp.data());
      ::_exit(127);
    }
    if (pipe_ends[1] >= 0) ::close(pipe_ends[1]);
    err_pipe_ = pipe_ends[0];
  }
  void Signal(int signal) const { ::kill(pid_, signal); }
  // The exit code, or 128 + signal when a signal ended it (as a shell reports it).
  int Wait() {
    if (err_pipe_ >= 0) {  // read to the end first: a full pipe would stop the tool
      char buffer[4096];
      for (ssize_t n; (n = ::read(err_pipe_, buffer, sizeof buffer)) > 0;) piped_err_.append(buffer, static_cast<std::size_t>(n));
      ::close(err_pipe_);
      err_pipe_ = -1;
      piped_ = true;
    }
    int status = 0;
    ::waitpid(pid_, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  std::string err() const { return piped_ ? piped_err_ : ReadAll(err_); }
  std::string out() const { return ReadAll(out_); }
  pid_t pid() const { return pid_; }

 private:
  fs::path out_, err_;
  pid_t pid_ = -1;
  int err_pipe_ = -1;  // stderr's pipe while the tool runs under a file size limit
  bool piped_ = false;
  std::string piped_err_;
};

struct Result {
  int exit_code;
  std::string out, err;
};

Result RunTool(const std::vector<std::string>& arguments, const fs::path& dir) {
  Tool tool(arguments, dir);
  const int code = tool.Wait();
  return {code, tool.out(), tool.err()};
}

// Names in `dir` that start with '.' and contain "staging" or "previous": what a run leaves only
// while it is running.
std::vector<std::string> Leftovers(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n[0] == '.' && (n.find(".staging-") != std::string::npos || n.find(".previous-") != std::string::npos)) {
      names.push_back(n);
    }
  }
  return names;
}

// Waits (up to 60 s) until `path` exists.
bool WaitFor(const fs::path& path) {
  const auto end = Clock::now() + std::chrono::seconds(60);
  while (Clock::now() < end) {
    if (fs::exists(path)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

class RunTransaction : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("ccgs_run_transaction_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    synth::GenerateOptions options;
    options.frames = 8;
    options.width = 64;
    options.height = 48;
    synth::GenerateRoom(options, (dir_ / "scene").string());
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  // A config writing into dir_/<output>; `extra` lines are appended.
  static fs::path Config(const std::string& name, const std::string& output, int max_frames, int iterations,
                         const std::string& extra = "") {
    const fs::path path = dir_ / (name + ".yaml");
    std::ofstream(path) << "dataset: {path: scene, max_frames: " << max_frames << "}\n"
                        << "output: " << output << "\n"
                        << "segmenter:\n  plugin: org.ccgs.segmenter.noisy_gt\n  options: {gt_dir: "
                        << (dir_ / "scene").string() << "}\n"
                        << "pointmap: {plugin: org.ccgs.pointmap.depth}\n"
                        << "associator: {plugin: org.ccgs.associator.pointmap}\n"
                        << "optimizer:\n  plugin: org.ccgs.optimizer.ccgs\n  options: {iterations: " << iterations
                        << ", max_initial_gaussians: 3000, device: cpu}\n"
                        << extra;
    return path;
  }
  static std::vector<std::string> Masks(const fs::path& output) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(output / "masks")) {
      if (e.is_regular_file()) names.push_back(e.path().filename().string());
    }
    std::sort(names.begin(), names.end());
    return names;
  }
  static fs::path dir_;
};
fs::path RunTransaction::dir_;

TEST_F(RunTransaction, ARerunReplacesTheWholeFolder) {
  const fs::path output = dir_ / "rerun";
  Result r = RunTool({"run", "--quiet", Config("rerun8", "rerun", 8, 20).string()}, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Masks(output).size(), 8u);
  EXPECT_TRUE(fs::exists(output / ".ccgs-output"));
  // Fewer frames: the old frames' masks must not stay beside the new ones.
  r = RunTool({"run", "--quiet", Config("rerun3", "rerun", 3, 20).string()}, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Masks(output), (std::vector<std::string>{"rgb_0.png", "rgb_1.png", "rgb_2.png"}));
  EXPECT_TRUE(Leftovers(dir_).empty());
  EXPECT_FALSE(fs::exists(dir_ / ".rerun.lock"));
}

// --until associate writes the optimiser's input into OUTPUT/stages and no field; --from optimise
// with other optimiser options trains from it without segmenting or associating again; other
// inputs to the earlier stages are refused, naming what changed.
TEST_F(RunTransaction, UntilAssociateThenFromOptimiseRerunsOnlyTheOptimiser) {
  Result r = RunTool({"run", "--quiet", "--json", "--until", "associate", Config("resume10", "resume", 3, 10).string()},
                     dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path out = dir_ / "resume";
  EXPECT_TRUE(fs::is_regular_file(out / "stages" / "optimise_input.json"));
  EXPECT_TRUE(fs::is_regular_file(out / "segmented_cloud.ply"));
  EXPECT_FALSE(fs::exists(out / "field.ply"));
  std::vector<std::string> ran;
  const auto until_summary = nlohmann::json::parse(r.out);
  for (const auto& s : until_summary["stages"]) ran.push_back(s["stage"]);
  EXPECT_EQ(ran, (std::vector<std::string>{"load", "segment", "pointmap", "associate", "write"}));

  r = RunTool({"run", "--quiet", "--json", "--from", "optimise", Config("resume12", "resume", 3, 12).string()}, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  ran.clear();
  for (const auto& s : summary["stages"]) ran.push_back(s["stage"]);
  EXPECT_EQ(ran, (std::vector<std::string>{"load", "associate", "optimise", "up", "clean", "write"}));
  EXPECT_NE(summary["stages"][1]["brief"].get<std::string>().find("reused from"), std::string::npos);
  EXPECT_EQ(summary["stages"][2]["figures"]["iterations"], 12);
  EXPECT_TRUE(fs::is_regular_file(out / "field.ply"));
  EXPECT_TRUE(fs::is_regular_file(out / "stages" / "optimise_input.json"));  // carried on for the next run

  // Four frames instead of three: the earlier stages' input changed.
  r = RunTool({"run", "--quiet", "--from", "optimise", Config("resume4", "resume", 4, 12).string()}, dir_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("stages/optimise_input.json: the stages before the optimiser were run with other inputs"),
            std::string::npos) << r.err;
  EXPECT_NE(r.err.find("training frames: was '3 frames"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("dataset selection: was 'stride 1, max_frames 3"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_regular_file(out / "field.ply"));  // the previous output stays

  r = RunTool({"run", "--quiet", "--from", "pointmap", Config("resume4", "resume", 4, 12).string()}, dir_);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = RunTool({"run", "--quiet", "--from", "optimise", Config("fresh", "never_run", 3, 12).string()}, dir_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("never_run/stages/optimise_input.json: no complete stage folder to start from"),
            std::string::npos) << r.err;
}

TEST_F(RunTransaction, ABadExportFormatFailsBeforeAnyStageAndKeepsThePreviousOutput) {
  const fs::path output = dir_ / "badformat";
  Result r = RunTool({"run", "--quiet", Config("good", "badformat", 3, 10).string()}, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string before = ReadAll(output / "summary.json");
  const fs::path config = Config("badformat", "badformat", 3, 100000, "export: {formats: [glb, nope]}\n");
  const auto start = Clock::now();
  r = RunTool({"run", "--quiet", config.string()}, dir_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_LT(Clock::now() - start, std::chrono::seconds(20));  // 100000 iterations never started
  EXPECT_EQ(r.err.rfind("error: " + config.string() + ": 'export.formats': unknown export format 'nope'", 0), 0u)
      << r.err;
  EXPECT_EQ(ReadAll(output / "summary.json"), before);
  EXPECT_TRUE(Leftovers(dir_).empty());
}

TEST_F(RunTransaction, ASecondRunOnTheSameOutputFailsAtOnceNamingTheHoldersPid) {
  // The lock as a running ccgs holds it: flock on .NAME.lock, which records the pid.
  const fs::path lock = dir_ / ".locked.lock";
  const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const std::string pid = std::to_string(::getpid());
  ASSERT_EQ(::write(fd, (pid + "\n").data(), pid.size() + 1), static_cast<ssize_t>(pid.size() + 1));
  const Result r = RunTool({"run", "--quiet", Config("locked", "locked", 3, 10).string()}, dir_);
  ::close(fd);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "error: " + (dir_ / "locked").string() + ": another ccgs process (pid " + pid +
                       ") is writing this output; wait for it to finish or choose another output\n");
  EXPECT_FALSE(fs::exists(dir_ / "locked"));
  fs::remove(lock);
}

TEST_F(RunTransaction, AFolderNotWrittenByCcgsIsNeverReplaced) {
  const fs::path output = dir_ / "precious";
  fs::create_directories(output);
  std::ofstream(output / "notes.txt") << "mine";
  const Result r = RunTool({"run", "--quiet", Config("precious", "precious", 3, 10).string()}, dir_);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "error: " + output.string() +
                       ": the folder exists, is not empty and was not written by ccgs (it has no .ccgs-output); "
                       "choose another output folder or remove it\n");
  EXPECT_EQ(ReadAll(output / "notes.txt"), "mine");
}

TEST_F(RunTransaction, SigintExits130AndKeepsThePreviousOutputOrThePartialResultOnRequest) {
  const fs::path output = dir_ / "interrupted";
  Result r = RunTool({"run", "--quiet", Config("short", "interrupted", 3, 10).string()}, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string before = ReadAll(output / "summary.json");
  const fs::path config = Config("long", "interrupted", 3, 1000000);
  for (const bool keep : {false, true}) {
    std::vector<std::string> arguments = {"run", "--quiet", config.string()};
    if (keep) arguments.push_back("--keep-partial");
    Tool tool(arguments, dir_);
    // Wait until it trains: the staging folder exists and the masks are being written later,
    // so give the optimiser a moment after the staging folder appears.
    ASSERT_TRUE(WaitFor(dir_ / (".interrupted.staging-" + std::to_string(tool.pid()))));
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    tool.Signal(SIGINT);
    EXPECT_EQ(tool.Wait(), 130) << tool.err();
    EXPECT_EQ(ReadAll(output / "summary.json"), before);
    EXPECT_TRUE(Leftovers(dir_).empty());
    if (!keep) {
      EXPECT_NE(tool.err().find("interrupted by SIGINT: " + output.string() + ": the previous output is unchanged\n"),
                std::string::npos)
          << tool.err();
      EXPECT_FALSE(fs::exists(dir_ / "interrupted.partial"));
    } else {
      EXPECT_NE(tool.err().find("interrupted by SIGINT: " + output.string() +
                                ": the previous output is unchanged; the partial result is in " + output.string() +
                                ".partial\n"),
                std::string::npos)
          << tool.err();
      const auto partial = nlohmann::json::parse(ReadAll(dir_ / "interrupted.partial" / "summary.json"));
      EXPECT_TRUE(partial["stopped_early"].get<bool>());
      EXPECT_TRUE(fs::exists(dir_ / "interrupted.partial" / "field.ply"));
    }
  }
  // SIGTERM is the same request: 143, previous output kept.
  Tool tool({"run", "--quiet", config.string()}, dir_);
  ASSERT_TRUE(WaitFor(dir_ / (".interrupted.staging-" + std::to_string(tool.pid()))));
  tool.Signal(SIGTERM);
  EXPECT_EQ(tool.Wait(), 143) << tool.err();
  EXPECT_EQ(ReadAll(output / "summary.json"), before);
}

// Every file under a folder with its size, and summary.json's text (which holds timings).
struct Snapshot {
  std::string names;    // one relative path per line
  std::string sizes;    // the same with sizes
  std::string summary;  // summary.json, "" without one
  bool operator==(const Snapshot& o) const { return sizes == o.sizes && summary == o.summary; }
};

Snapshot Take(const fs::path& folder) {
  Snapshot s;
  if (!fs::exists(folder)) return {"(missing)", "(missing)", ""};
  std::vector<std::pair<std::string, std::uintmax_t>> files;
  for (const auto& e : fs::recursive_directory_iterator(folder)) {
    // A killed writer's temporaries are not part of the output (the next writer removes them).
    const std::string name = e.path().filename().string();
    if (name.find(".tmp-") != std::string::npos || name.ends_with(".commit")) continue;
    if (e.is_regular_file()) files.emplace_back(e.path().lexically_relative(folder).string(), e.file_size());
  }
  std::sort(files.begin(), files.end());
  for (const auto& [name, size] : files) {
    s.names += name + "\n";
    s.sizes += name + " " + (name == "summary.json" ? "" : std::to_string(size)) + "\n";
  }
  s.summary = ReadAll(folder / "summary.json");
  return s;
}

// Kills a command at evenly spread moments of its run time and checks after each kill that the
// output is the one before the kill or a complete new one (never a mix), then that the next run
// succeeds and leaves no staging folder. A complete new output has the file list of a finished
// run; a run's summary.json differs between runs (timings), so there a new output also needs a
// new summary.json, and sizes are compared only for commands whose output is deterministic.
// `settle`, when given, runs before each look at the output (what a reader does first).
void KillAtEveryStage(const std::vector<std::string>& arguments, const fs::path& dir, const fs::path& output,
                      bool deterministic, const std::function<void()>& settle = {}) {
  Result r = RunTool(arguments, dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The quickest of three runs: on a busy machine one slow reference run would put most kill
  // moments after a quicker run has already finished.
  auto duration = Clock::duration::max();
  for (int i = 0; i < 3; ++i) {
    const auto start = Clock::now();
    r = RunTool(arguments, dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    duration = std::min(duration, Clock::now() - start);
  }
  const Snapshot finished = Take(output);
  constexpr int kMoments = 12;
  int killed_while_running = 0;
  for (int k = 0; k < kMoments; ++k) {
    if (settle) settle();
    const Snapshot before = Take(output);
    Tool tool(arguments, dir, Ending::kKilled);
    std::this_thread::sleep_for(duration * k / kMoments);
    tool.Signal(SIGKILL);
    killed_while_running += tool.Wait() == 128 + SIGKILL;
    if (settle) settle();
    const Snapshot after = Take(output);
    const bool complete_new = deterministic ? after.sizes == finished.sizes
                                            : after.names == finished.names && after.summary != before.summary;
    EXPECT_TRUE(after == before || complete_new)
        << "killed after " << k << "/" << kMoments << " of the run; the output is neither the old nor a new one:\n"
        << after.sizes << "\nbefore:\n" << before.sizes;
  }
  EXPECT_GE(killed_while_running, kMoments / 2);
  r = RunTool(arguments, dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Take(output).names, finished.names);
  EXPECT_TRUE(Leftovers(output.parent_path()).empty());
  for (const auto& e : fs::recursive_directory_iterator(output.parent_path())) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find(".tmp-"), std::string::npos) << "a killed writer's temporary stayed: " << e.path();
  }
}

TEST_F(RunTransaction, SigkillDuringRunLeavesTheOldOrTheNewOutput) {
  const fs::path config = Config("killed", "killed", 4, 30, "export: {formats: [ply, cloud], per_object: true}\n");
  KillAtEveryStage({"run", "--quiet", config.string()}, dir_, dir_ / "killed", false);
}

TEST_F(RunTransaction, SigkillDuringGenerateLeavesTheOldOrTheNewDataset) {
  fs::create_directories(dir_ / "generated");
  KillAtEveryStage({"generate", "--quiet", "--out", (dir_ / "generated" / "room").string(), "--frames", "12",
                    "--size", "96x72"},
                   dir_, dir_ / "generated" / "room", true);
}

TEST_F(RunTransaction, SigkillDuringExportLeavesTheOldOrTheNewExport) {
  const Result r = RunTool({"run", "--quiet", Config("toexport", "toexport", 3, 10).string()}, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  fs::create_directories(dir_ / "exports");
  KillAtEveryStage({"export", (dir_ / "toexport" / "field.ply").string(), "--out", (dir_ / "exports" / "e").string(),
                    "--format", "all", "--per-object"},
                   dir_, dir_ / "exports" / "e", true);
}

}  // namespace

namespace {

// The sizes of the files under `path` (or of the file itself): limits just below up to 12 of them,
// spread over the range from the smallest to the largest, let the smaller files be written and
// stop the first one that grows past the limit.
std::vector<std::uint64_t> LimitsBelowFileSizes(const std::vector<fs::path>& paths) {
  std::vector<std::uintmax_t> sizes;
  for (const fs::path& path : paths) {
    if (fs::is_regular_file(path) && fs::file_size(path) > 0) sizes.push_back(fs::file_size(path));
    if (!fs::is_directory(path)) continue;
    for (const auto& e : fs::recursive_directory_iterator(path)) {
      if (e.is_regular_file() && e.file_size() > 0) sizes.push_back(e.file_size());
    }
  }
  std::sort(sizes.begin(), sizes.end());
  sizes.erase(std::unique(sizes.begin(), sizes.end()), sizes.end());
  std::vector<std::uint64_t> limits;
  if (sizes.empty()) return limits;
  for (std::size_t k = 0; k < 12; ++k) {
    const std::uintmax_t size = sizes[k * (sizes.size() - 1) / 11];
    if (limits.empty() || limits.back() != size - 1) limits.push_back(size - 1);
  }
  return limits;
}

// Every file under `folder`, by relative path, with its bytes ("(missing)" without the folder).
std::map<std::string, std::string> Contents(const fs::path& folder) {
  std::map<std::string, std::string> files;
  if (!fs::exists(folder)) return {{"(missing)", ""}};
  for (const auto& e : fs::recursive_directory_iterator(folder)) {
    const std::string name = e.path().lexically_relative(folder).string();
    files[name] = e.is_regular_file() ? ReadAll(e.path()) : "(folder)";
  }
  return files;
}

// Runs `arguments` once under each file size limit, as on a disk that fills up at that write:
// each run must exit 1 with a message starting "error: " that does not name a staging folder, and
// `check(limit)` then looks at what the run left.
void UnderEachLimit(const std::vector<std::string>& arguments, const fs::path& dir,
                    const std::vector<std::uint64_t>& limits, const std::function<void(std::uint64_t)>& check) {
  ASSERT_FALSE(limits.empty());
  for (const std::uint64_t limit : limits) {
    Tool tool(arguments, dir, Ending::kOwn, limit);
    const int code = tool.Wait();
    const std::string err = tool.err();
    EXPECT_EQ(code, 1) << "files limited to " << limit << " bytes: " << err;
    EXPECT_EQ(err.rfind("error: ", 0), 0u) << "limit " << limit << ": " << err;
    EXPECT_EQ(err.find(".staging-"), std::string::npos) << "the message names the staging folder: " << err;
    check(limit);
  }
}

// The disk fills up at some write of a run: every file of the run may be the one that cannot be
// written (field, masks, point cloud, report, exports, summary, progress log). Each such run must
// leave the previous complete output exactly as it was, with no staging folder or temporary beside it.
TEST_F(RunTransaction, AWriteThatFailsPartWayLeavesThePreviousOutputAndExitsNonZero) {
  const fs::path output = dir_ / "fullness";
  const fs::path config = Config("fullness", "fullness", 3, 10, "export: {formats: [ply, cloud], per_object: true}\n");
  Result r = RunTool({"run", "--quiet", config.string()}, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Snapshot finished = Take(output);
  const std::vector<std::uint64_t> limits = LimitsBelowFileSizes({output});
  ASSERT_GE(limits.size(), 4u);
  UnderEachLimit({"run", "--quiet", config.string()}, dir_, limits, [&](std::uint64_t limit) {
    EXPECT_TRUE(Take(output) == finished) << "limit " << limit << " bytes: the previous output changed";
    EXPECT_TRUE(Leftovers(dir_).empty()) << "limit " << limit;
  });
  r = RunTool({"run", "--quiet", config.string()}, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Take(output).names, finished.names);
}

// `ccgs export` on a full disk: the previous export folder is replaced only by a complete one, so
// a failed write at any of its files leaves it byte for byte, and its folder holds nothing else.
TEST_F(RunTransaction, AnExportThatCannotWriteAFileLeavesThePreviousExport) {
  const Result run = RunTool({"run", "--quiet", Config("fullexport", "fullexport", 3, 10).string()}, dir_);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const fs::path exports = dir_ / "fullexports";
  fs::create_directories(exports);
  const std::vector<std::string> arguments = {"export", (dir_ / "fullexport" / "field.ply").string(), "--out",
                                              (exports / "e").string(), "--format", "all", "--per-object"};
  const Result first = RunTool(arguments, dir_);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const auto previous = Contents(exports);
  const auto input = Contents(dir_ / "fullexport");
  const std::vector<std::uint64_t> limits = LimitsBelowFileSizes({exports / "e"});
  ASSERT_GE(limits.size(), 4u);
  UnderEachLimit(arguments, dir_, limits, [&](std::uint64_t limit) {
    EXPECT_TRUE(Contents(exports) == previous) << "limit " << limit << " bytes: the previous export changed";
    EXPECT_TRUE(Contents(dir_ / "fullexport") == input) << "limit " << limit << " bytes: the field changed";
    EXPECT_TRUE(Leftovers(exports).empty()) << "limit " << limit;
  });
  const Result again = RunTool(arguments, dir_);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_TRUE(Contents(exports) == previous);  // the export is deterministic
}

// `ccgs edit` on a full disk: the output PLY and its sidecar change together or not at all (the
// previous pair stays byte for byte, with no temporary or journal beside it), and the input
// field and its sidecar never change. The PLY is written first: a move writes a PLY larger than
// its sidecar, so every limit stops the PLY; the smallest object extracted is a PLY smaller than
// its sidecar (which holds the classifier), so a limit between the two stops the sidecar.
TEST_F(RunTransaction, AnEditThatCannotWriteLeavesThePreviousFieldAndSidecar) {
  const Result run = RunTool({"run", "--quiet", Config("fulledit", "fulledit", 3, 10).string()}, dir_);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const fs::path field = dir_ / "fulledit" / "field.ply";
  ASSERT_TRUE(fs::exists(dir_ / "fulledit" / "field.field.json"));
  std::map<sdk::label_t, std::size_t> counts;
  for (const sdk::label_t l : scene::ReadFieldPly(field).labels) {
    if (l != sdk::kNoObject) ++counts[l];
  }
  ASSERT_FALSE(counts.empty());
  const sdk::label_t largest = counts.rbegin()->first;
  const sdk::label_t smallest =
      std::min_element(counts.begin(), counts.end(), [](const auto& a, const auto& b) { return a.second < b.second; })->first;
  const fs::path edits = dir_ / "fulledits";
  for (const auto& [edit, value] : std::vector<std::pair<std::string, std::string>>{
           {"--move", std::to_string(largest) + ":0.5,0,0"}, {"--extract", std::to_string(smallest)}}) {
    SCOPED_TRACE(edit);
    fs::remove_all(edits);
    fs::create_directories(edits);
    const fs::path out = edits / "g.ply";
    const std::vector<std::string> arguments = {"edit", field.string(), "--out", out.string(), edit, value};
    const Result first = RunTool(arguments, dir_);
    ASSERT_EQ(first.exit_code, 0) << first.err;
    ASSERT_TRUE(fs::exists(edits / "g.field.json"));
    if (edit == "--extract") ASSERT_LT(fs::file_size(out), fs::file_size(edits / "g.field.json"));
    const auto previous = Contents(edits);
    const auto input = Contents(dir_ / "fulledit");
    // Below each of the two files, and limits that stop the first write at once.
    std::vector<std::uint64_t> limits = LimitsBelowFileSizes({out, edits / "g.field.json"});
    for (const std::uint64_t small : {1, 64, 256}) limits.insert(limits.begin(), small);
    UnderEachLimit(arguments, dir_, limits, [&](std::uint64_t limit) {
      EXPECT_TRUE(Contents(edits) == previous) << "limit " << limit << " bytes: the previous edit changed";
      EXPECT_TRUE(Contents(dir_ / "fulledit") == input) << "limit " << limit << " bytes: the input changed";
      EXPECT_NO_THROW(scene::ReadFieldPly(out)) << "limit " << limit;
    });
    const Result again = RunTool(arguments, dir_);
    ASSERT_EQ(again.exit_code, 0) << again.err;
    EXPECT_TRUE(Contents(edits) == previous);
  }
}

TEST_F(RunTransaction, SigkillDuringEditLeavesTheOldOrTheNewFieldAndSidecar) {
  const Result r = RunTool({"run", "--quiet", Config("toedit", "toedit", 3, 10).string()}, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(dir_ / "toedit" / "field.field.json"));
  fs::create_directories(dir_ / "edits");
  const fs::path out = dir_ / "edits" / "g.ply";
  sdk::label_t id = sdk::kNoObject;
  for (const sdk::label_t l : scene::ReadFieldPly(dir_ / "toedit" / "field.ply").labels) id = std::max(id, l);
  ASSERT_NE(id, sdk::kNoObject);
  // The reader finishes a commit a killed writer left; a mix of the old PLY and the new sidecar
  // (or the reverse) shows as sizes that match neither complete pair.
  const auto settle = [&] {
    if (fs::exists(out)) scene::ReadFieldPly(out);
  };
  KillAtEveryStage({"edit", (dir_ / "toedit" / "field.ply").string(), "--out", out.string(), "--move", std::to_string(id) + ":0.5,0,0"},
                   dir_, dir_ / "edits", true, settle);
}

}  // namespace
