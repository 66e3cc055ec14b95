#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <link.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/command_line.h"
#include "framework/core/crash_report.h"
#include "framework/core/device.h"
#include "framework/core/parallel_for.h"

namespace fs = std::filesystem;
using namespace ccgs;

TEST(ParallelFor, VisitsEveryIndexExactlyOnce) {
  for (int threads : {1, 2, 4}) {
    core::SetThreadCount(threads);
    std::vector<std::atomic<int>> hits(10007);
    core::ParallelFor(static_cast<std::int64_t>(hits.size()), [&](std::int64_t i) { hits[i]++; });
    for (auto& h : hits) ASSERT_EQ(h.load(), 1);
  }
  core::SetThreadCount(2);
}

// Many short loops back to back: a worker still leaving one loop must never take a chunk of the
// next (the pool once let it: a chunk ran twice, another never, and the caller returned early or
// waited forever). Every index of every loop is visited exactly once.
TEST(ParallelFor, BackToBackShortLoopsVisitEveryIndexOnce) {
  for (int threads : {2, 8}) {
    core::SetThreadCount(threads);
    for (int loop = 0; loop < 20000; ++loop) {
      const int n = 2 + loop % 23;
      std::vector<std::atomic<int>> hits(static_cast<std::size_t>(n));
      core::ParallelForRange(n, 1, [&](std::int64_t begin, std::int64_t end) {
        for (std::int64_t i = begin; i < end; ++i) hits[static_cast<std::size_t>(i)]++;
      });
      for (int i = 0; i < n; ++i) ASSERT_EQ(hits[static_cast<std::size_t>(i)].load(), 1) << "loop " << loop << ", index " << i;
    }
  }
  core::SetThreadCount(2);
}

TEST(ParallelFor, RethrowsTheBodysException) {
  core::SetThreadCount(2);
  EXPECT_THROW(core::ParallelFor(1000, [](std::int64_t i) {
                 if (i == 517) throw std::runtime_error("boom");
               }),
               std::runtime_error);
  // The pool keeps working afterwards.
  std::atomic<std::int64_t> sum{0};
  core::ParallelFor(100, [&](std::int64_t i) { sum += i; });
  EXPECT_EQ(sum.load(), 4950);
}

TEST(ParallelFor, NestedCallsRunInline) {
  core::SetThreadCount(2);
  std::atomic<int> total{0};
  core::ParallelFor(8, [&](std::int64_t) { core::ParallelFor(8, [&](std::int64_t) { total++; }); });
  EXPECT_EQ(total.load(), 64);
}

// fork() keeps only the calling thread: a child that found the parent's pool would wait forever
// for workers that do not exist. It starts a pool of its own instead. In an AddressSanitizer
// build the new workers of such a child do not always start (seen with GCC 12's runtime under
// load); the loop then completes on the calling thread, and only that is checked there.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kChildWorkersStartReliably = false;
#else
constexpr bool kChildWorkersStartReliably = true;
#endif

TEST(ParallelFor, AForkedChildRunsParallelLoopsWithWorkersOfItsOwn) {
  const int threads_before = core::ThreadCount();
  core::SetThreadCount(4);
  std::atomic<int> warm{0};
  core::ParallelFor(64, [&](std::int64_t) { warm++; });  // the parent's workers are running
  ASSERT_EQ(warm.load(), 64);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::alarm(20);  // a hang ends the child (SIGALRM) instead of the test
    std::atomic<std::int64_t> sum{0};
    std::atomic<int> other_threads{0};
    const std::thread::id self = std::this_thread::get_id();
    // Each item waits (up to 5 s, so that a loaded machine cannot make this flaky) until another
    // thread has taken one: with workers of its own the child gets there at once.
    const auto start = std::chrono::steady_clock::now();
    core::ParallelFor(64, [&](std::int64_t i) {
      sum += i;
      if (std::this_thread::get_id() != self) other_threads++;
      while (kChildWorkersStartReliably && other_threads == 0 &&
             std::chrono::steady_clock::now() - start < std::chrono::seconds(5))
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    });
    ::_exit(sum == 63 * 64 / 2 ? (other_threads > 0 || !kChildWorkersStartReliably ? 0 : 2) : 1);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status)) << "ended by signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 0);  // 2: the child ran the loop inline
  // And the parent's pool still works.
  warm = 0;
  core::ParallelFor(64, [&](std::int64_t) { warm++; });
  EXPECT_EQ(warm.load(), 64);
  core::SetThreadCount(threads_before);
}

// A forked child that crashes inside a stage: ended by the signal itself (for its parent to name)
// and, having forgotten them, without removing the parent's registered paths.
TEST(StageCrashScope, AForkedChildEndsByTheSignalAndLeavesTheParentsPaths) {
  const fs::path kept = fs::temp_directory_path() / ("ccgs_crash_kept_" + std::to_string(::getpid()));
  std::ofstream(kept) << "the parent's";
  core::RegisterCrashCleanup(kept.string());
  auto crash_in_child = [&](bool forget) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      const rlimit no_core{0, 0};
      ::setrlimit(RLIMIT_CORE, &no_core);
      if (forget) core::ForgetCrashCleanups();
      core::EndCrashesBySignal();
      core::StageCrashScope scope("segment", "org.example.crashing");
      std::raise(SIGBUS);
      ::_exit(0);
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    return status;
  };
  int status = crash_in_child(true);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGBUS);
  EXPECT_TRUE(fs::exists(kept));
  // Without forgetting, the child's crash handler removes what is registered.
  status = crash_in_child(false);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_FALSE(fs::exists(kept));
  core::UnregisterCrashCleanup(kept.string());
  EXPECT_EQ(core::FatalSignalName(SIGSEGV), "SIGSEGV");
  EXPECT_EQ(core::FatalSignalName(SIGKILL), "SIGKILL");
  EXPECT_EQ(core::FatalSignalName(SIGABRT), "SIGABRT");
}

// Deep enough to overflow any thread's stack; the volatile buffer keeps every frame.
int Recurse(int depth) {
  volatile char frame[1024];
  frame[0] = static_cast<char>(depth);
  return depth > 1000000000 ? frame[0] : Recurse(depth + 1) + frame[0];
}

// A stage's work that overflows the stack of a ParallelFor worker (not the thread that opened the
// scope) is still named, because every worker has an alternate signal stack for the handler.
TEST(StageCrashScopeDeathTest, AStackOverflowOnAWorkerThreadIsNamed) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        core::SetThreadCount(4);
        const std::thread::id caller = std::this_thread::get_id();
        core::StageCrashScope scope("segment", "org.example.deep");
        core::StageCrashScope::SetWhere("on frame 7 (rgb_7)");
        std::atomic<int> arrived{0};
        core::ParallelFor(8, [&](std::int64_t) {
          if (std::this_thread::get_id() != caller) {
            // The workers start overflowing together (or after a second), so that their crashes
            // race for the report.
            arrived.fetch_add(1);
            const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(1);
            while (arrived.load() < 3 && std::chrono::steady_clock::now() < until) std::this_thread::yield();
            std::exit(Recurse(0) == 0 ? 3 : 4);
          }
          std::this_thread::sleep_for(std::chrono::seconds(2));  // the workers take the other chunks
        });
        std::exit(5);
      },
      ::testing::ExitedWithCode(128 + SIGSEGV),
      // Three workers overflow at about the same time: one of them reports, in one piece.
      ::testing::AllOf(
          ::testing::ContainsRegex("error: segment stage \\(org\\.example\\.deep\\) crashed \\(SIGSEGV\\) on frame 7 \\(rgb_7\\)\n"),
          ::testing::Not(::testing::ContainsRegex("crashed(.|\n)*crashed"))));
}

// The worker stacks for crash reports live on the heap: a static thread_local buffer in a ccgs
// library is part of the TLS block every thread of the process gets zeroed when it starts, which
// made the tens of thousands of short threads of Open3D's Poisson reconstruction cost seconds.
TEST(StageCrashScope, CcgsLibrariesAddLittleToEveryThreadsStaticTls) {
  core::PrepareThreadForCrashReports();
  struct Found {
    std::size_t libraries = 0;
    std::size_t tls_bytes = 0;
  } found;
  dl_iterate_phdr(
      [](dl_phdr_info* info, std::size_t, void* data) {
        auto* f = static_cast<Found*>(data);
        const std::string name = info->dlpi_name ? info->dlpi_name : "";
        if (name.find("libccgs_") == std::string::npos) return 0;
        ++f->libraries;
        for (int k = 0; k < info->dlpi_phnum; ++k) {
          if (info->dlpi_phdr[k].p_type == PT_TLS) f->tls_bytes += info->dlpi_phdr[k].p_memsz;
        }
        return 0;
      },
      &found);
  ASSERT_GE(found.libraries, 1u);  // libccgs_core at least
  EXPECT_LT(found.tls_bytes, 4096u) << "thread-local storage of the ccgs libraries";
}

TEST(AtomicFile, WritesCompleteFileAndLeavesNothingOnFailure) {
  const fs::path dir = fs::temp_directory_path() / ("ccgs_core_test_atomic_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path target = dir / "out.txt";
  core::WriteStreamAtomically(target, [](std::ostream& out) { out << "hello"; }, false);
  std::ifstream in(target);
  std::string text;
  in >> text;
  EXPECT_EQ(text, "hello");

  const fs::path failed = dir / "failed.txt";
  EXPECT_THROW(core::WriteStreamAtomically(failed,
                                           [](std::ostream& out) {
                                             out << "half";
                                             throw Error("interrupted");
                                           }),
               Error);
  EXPECT_FALSE(fs::exists(failed));
  int entries = 0;
  for (auto& e : fs::directory_iterator(dir)) entries += e.path().filename() != "out.txt";
  EXPECT_EQ(entries, 0) << "a temporary file was left behind";
  fs::remove_all(dir);
}

TEST(AtomicFile, MissingFolderIsAnErrorNamingTheFile) {
  try {
    core::WriteStreamAtomically("/nonexistent_ccgs_dir/x.ply", [](std::ostream&) {});
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_ccgs_dir/x.ply"), std::string::npos);
  }
}

TEST(Device, ParsesSpecsAndRejectsGarbage) {
  EXPECT_EQ(core::ResolveDevice("cpu").type, core::DeviceType::kCpu);
  const core::Device automatic = core::ResolveDevice("auto");
  EXPECT_EQ(automatic.is_cuda(), core::CudaDeviceCount() > 0);
  EXPECT_THROW(core::ResolveDevice("gpu"), InputError);
  EXPECT_THROW(core::ResolveDevice("cuda:x"), InputError);
  if (core::CudaDeviceCount() == 0) {
    EXPECT_THROW(core::ResolveDevice("cuda"), InputError);
  }
}

namespace {

std::string Read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string Field(const std::string& name) { return std::to_string(name.size()) + ":" + name; }

// A journal as AtomicFileSet::Commit writes it (the format its header documents).
std::string JournalText(const std::vector<std::pair<std::string, core::FileDigest>>& renames_from,
                        const std::vector<std::string>& renames_to, const std::vector<std::string>& removals) {
  std::string text = "ccgs-file-set 2\n";
  for (std::size_t i = 0; i < renames_from.size(); ++i) {
    text += "rename " + Field(renames_from[i].first) + " " + Field(renames_to[i]) + " " +
            std::to_string(renames_from[i].second.bytes) + " " + renames_from[i].second.checksum + "\n";
  }
  for (const auto& r : removals) text += "remove " + Field(r) + "\n";
  return text + "checksum " + core::ChecksumOf(text) + "\n";
}

void WritePrivate(const fs::path& path, const std::string& text, fs::perms perms = fs::perms::owner_read | fs::perms::owner_write) {
  std::ofstream(path, std::ios::binary) << text;
  fs::permissions(path, perms);
}

int Entries(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.path().filename().string().size() > 0;
  return n;
}

}  // namespace

TEST(AtomicFileSet, AKilledCommitIsFinishedByTheNextReader) {
  const fs::path dir = fs::temp_directory_path() / ("ccgs_core_test_fileset_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "a.ply") << "old a";
  std::ofstream(dir / "a.json") << "old b";
  {
    core::AtomicFileSet files(dir / ".a.commit");
    const fs::path staged = files.Stage(dir / "a.ply");
    // Staged files are private until committed.
    EXPECT_EQ(fs::status(staged).permissions() & fs::perms::all, fs::perms::owner_read | fs::perms::owner_write);
    std::ofstream(staged) << "new a";
    files.Remove(dir / "a.json");
    files.Commit();
  }
  EXPECT_EQ(Read(dir / "a.ply"), "new a");
  EXPECT_FALSE(fs::exists(dir / "a.json"));
  EXPECT_FALSE(fs::exists(dir / ".a.commit"));
  EXPECT_EQ(Entries(dir), 1);
  // What a writer killed right after writing its journal leaves: the journal and one temporary
  // already moved, the other not.
  WritePrivate(dir / ".a.tmp-1-0.ply", "newer a");
  const core::FileDigest a = core::DigestFile(dir / ".a.tmp-1-0.ply");
  WritePrivate(dir / "a.json", "newer b");
  const core::FileDigest b = core::DigestFile(dir / "a.json");
  WritePrivate(dir / ".a.commit", JournalText({{".a.tmp-1-0.ply", a}, {".a.tmp-1-1.json", b}}, {"a.ply", "a.json"}, {}));
  core::CompleteFileSet(dir / ".a.commit");
  EXPECT_EQ(Read(dir / "a.ply"), "newer a");
  EXPECT_EQ(Read(dir / "a.json"), "newer b");
  EXPECT_FALSE(fs::exists(dir / ".a.commit"));
  EXPECT_FALSE(fs::exists(dir / ".a.tmp-1-0.ply"));
  // A temporary of a process that is gone is removed; one of a live process is not.
  std::ofstream(dir / ".a.tmp-999999999-0.ply") << "stale";
  std::ofstream(dir / (".a.tmp-" + std::to_string(::getpid()) + "-7.ply")) << "mine";
  EXPECT_EQ(core::RemoveStaleTemporaries(dir / "a.ply"), 1);
  EXPECT_TRUE(fs::exists(dir / (".a.tmp-" + std::to_string(::getpid()) + "-7.ply")));
  fs::remove_all(dir);
}

TEST(AtomicFileSet, NamesWithNewlinesAndTabsCannotSplitARecord) {
  const fs::path dir = fs::temp_directory_path() / ("ccgs_core_test_names_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "keep.ply") << "keep";
  const fs::path odd = dir / "x\nremove\tkeep.ply";
  {
    core::AtomicFileSet files(dir / ".x.commit");
    std::ofstream(files.Stage(odd)) << "new";
    files.Commit();
  }
  EXPECT_EQ(Read(odd), "new");
  EXPECT_EQ(Read(dir / "keep.ply"), "keep");
  EXPECT_EQ(Entries(dir), 2) << "a temporary or the journal was left";
  // The same name through a journal replayed after a kill.
  WritePrivate(dir / ".x.tmp-1-0.ply", "newer");
  WritePrivate(dir / ".x.commit", JournalText({{".x.tmp-1-0.ply", core::DigestFile(dir / ".x.tmp-1-0.ply")}},
                                              {odd.filename().string()}, {}));
  core::CompleteFileSet(dir / ".x.commit");
  EXPECT_EQ(Read(odd), "newer");
  EXPECT_EQ(Read(dir / "keep.ply"), "keep");
  EXPECT_EQ(Entries(dir), 2);
  fs::remove_all(dir);
}

TEST(AtomicFileSet, AJournalThatDoesNotMatchItsFilesIsSetAsideUnreplayed) {
  const fs::path dir = fs::temp_directory_path() / ("ccgs_core_test_planted_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "keep.ply") << "keep";
  std::ofstream(dir / "a.ply") << "restored by hand";
  WritePrivate(dir / ".a.tmp-1-0.ply", "staged");
  const core::FileDigest staged = core::DigestFile(dir / ".a.tmp-1-0.ply");
  const auto replayed_nothing = [&](const std::string& journal, const std::string& why,
                                    fs::perms perms = fs::perms::owner_read | fs::perms::owner_write) {
    WritePrivate(dir / ".a.commit", journal, perms);
    core::CompleteFileSet(dir / ".a.commit");
    EXPECT_EQ(Read(dir / "keep.ply"), "keep") << why;
    EXPECT_EQ(Read(dir / "a.ply"), "restored by hand") << why;
    EXPECT_TRUE(fs::exists(dir / ".a.tmp-1-0.ply")) << why;
    EXPECT_FALSE(fs::exists(dir / ".a.commit")) << why;
    const fs::path aside = dir / (".a.commit.rejected-" + std::to_string(::getpid()));
    EXPECT_EQ(Read(aside), journal) << why;
    fs::remove(aside);
  };
  // The old tab-separated format (a name with a tab or newline could split its records).
  replayed_nothing("remove\tkeep.ply\n", "old format");
  // A record changed after the checksum was written.
  std::string tampered = JournalText({{".a.tmp-1-0.ply", staged}}, {"a.ply"}, {});
  tampered.replace(tampered.find("a.ply"), 5, "b.ply");
  replayed_nothing(tampered, "tampered");
  // Cut short: no checksum record.
  const std::string whole = JournalText({{".a.tmp-1-0.ply", staged}}, {"a.ply"}, {"keep.ply"});
  replayed_nothing(whole.substr(0, whole.find("checksum")), "cut short");
  // A temporary whose bytes differ from the journal's record.
  core::FileDigest other = staged;
  other.checksum = "0000000000000000";
  replayed_nothing(JournalText({{".a.tmp-1-0.ply", other}}, {"a.ply"}, {"keep.ply"}), "wrong checksum");
  // A stale journal over a pair restored by hand: its temporary gone, the target another file.
  replayed_nothing(JournalText({{".a.tmp-9-9.ply", staged}}, {"a.ply"}, {"keep.ply"}), "stale");
  // A name leaving the folder.
  replayed_nothing(JournalText({{".a.tmp-1-0.ply", staged}}, {"../a.ply"}, {}), "leaves the folder");
  // A journal others may write (ccgs writes 0600).
  replayed_nothing(JournalText({{".a.tmp-1-0.ply", staged}}, {"a.ply"}, {"keep.ply"}), "mode 0666",
                   fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_write | fs::perms::others_write |
                       fs::perms::group_read | fs::perms::others_read);
  // A link as the journal.
  std::ofstream(dir / "elsewhere") << JournalText({{".a.tmp-1-0.ply", staged}}, {"a.ply"}, {"keep.ply"});
  fs::create_symlink("elsewhere", dir / ".a.commit");
  core::CompleteFileSet(dir / ".a.commit");
  EXPECT_EQ(Read(dir / "keep.ply"), "keep");
  EXPECT_EQ(Read(dir / "a.ply"), "restored by hand");
  fs::remove_all(dir);
}

TEST(AtomicFile, DigestsDifferForOneChangedByteAndAgreeWithMemory) {
  const fs::path dir = fs::temp_directory_path() / ("ccgs_core_test_digest_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string bytes(3 * (1 << 20) + 13, '\0');
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>((i * 2654435761u) >> 13);
  std::ofstream(dir / "a", std::ios::binary) << bytes;
  const core::FileDigest a = core::DigestFile(dir / "a");
  EXPECT_EQ(a.bytes, bytes.size());
  EXPECT_EQ(a.checksum, core::ChecksumOf(bytes));
  EXPECT_EQ(a.checksum.size(), 16u);
  bytes[(1 << 20) + 5] ^= 1;
  EXPECT_NE(core::ChecksumOf(bytes), a.checksum);
  EXPECT_NE(core::ChecksumOf(bytes.substr(0, bytes.size() - 1)), core::ChecksumOf(bytes.substr(0, bytes.size() - 1) + '\0'));
  fs::remove_all(dir);
}

namespace ccgs {
namespace {

// argv for a CommandLine: the program name, then `arguments`.
struct Argv {
  explicit Argv(std::vector<std::string> arguments) : strings(std::move(arguments)) {
    strings.insert(strings.begin(), "program");
    for (std::string& s : strings) pointers.push_back(s.data());
  }
  int argc() const { return static_cast<int>(pointers.size()); }
  char** argv() { return pointers.data(); }
  std::vector<std::string> strings;
  std::vector<char*> pointers;
};

TEST(CommandLine, WalksFlagsValuesAndPositionals) {
  Argv args({"--views", "200", "--size", "640x480", "--counts", "10,,300", "--sizes", "160x120,320x240", "--w",
             "0.25", "--json", "result", "--list", ""});
  core::CommandLine line(args.argc(), args.argv());
  std::vector<std::string> seen;
  while (line.Next()) {
    seen.push_back(line.argument());
    if (line.Is("--views")) {
      EXPECT_EQ(line.Integer(1, 1000), 200);
    } else if (line.Is("--size")) {
      const core::ImageSize size = line.Size();
      EXPECT_EQ(size.width, 640);
      EXPECT_EQ(size.height, 480);
    } else if (line.Is("--counts")) {
      EXPECT_EQ(line.IntegerList(1), (std::vector<long long>{10, 300}));  // empty items dropped
    } else if (line.Is("--sizes")) {
      const auto sizes = line.SizeList();
      ASSERT_EQ(sizes.size(), 2u);
      EXPECT_EQ(sizes[1].width, 320);
      EXPECT_EQ(sizes[1].height, 240);
    } else if (line.Is("--w")) {
      EXPECT_DOUBLE_EQ(line.Number(0, 1), 0.25);
    } else if (line.Is("--list")) {
      EXPECT_TRUE(line.List().empty());  // an empty value is an empty list
    } else {
      EXPECT_EQ(line.IsFlag(), line.argument() == "--json");
    }
  }
  EXPECT_EQ(seen, (std::vector<std::string>{"--views", "--size", "--counts", "--sizes", "--w", "--json", "result", "--list"}));
}

// Each problem is a UsageError naming the flag and what it got.
TEST(CommandLine, ProblemsNameTheFlagAndTheValue) {
  const auto problem = [](std::vector<std::string> arguments, auto read) -> std::string {
    Argv args(std::move(arguments));
    core::CommandLine line(args.argc(), args.argv());
    EXPECT_TRUE(line.Next());
    try {
      read(line);
    } catch (const core::UsageError& e) {
      return e.what();
    }
    return "no error";
  };
  const auto integer = [](core::CommandLine& l) { l.Integer(0, 3); };
  EXPECT_EQ(problem({"--sh-degree", "4"}, integer), "--sh-degree '4': expected an integer in 0..3");
  EXPECT_EQ(problem({"--sh-degree", "2x"}, integer), "--sh-degree '2x': expected an integer in 0..3");
  EXPECT_EQ(problem({"--sh-degree"}, integer), "--sh-degree needs a value");
  EXPECT_EQ(problem({"--n", "99999999999999999999"}, [](core::CommandLine& l) { l.Integer(1); }),
            "--n '99999999999999999999': expected an integer >= 1");
  EXPECT_EQ(problem({"--counts", "5,-1"}, [](core::CommandLine& l) { l.IntegerList(1); }),
            "--counts '-1': expected an integer >= 1");
  EXPECT_EQ(problem({"--w", "nan"}, [](core::CommandLine& l) { l.Number(0, 1); }), "--w 'nan': expected a number in 0..1");
  EXPECT_EQ(problem({"--size", "640x"}, [](core::CommandLine& l) { l.Size(); }),
            "--size '640x': expected WxH with both sides between 1 and 16384, e.g. 320x240");
  EXPECT_EQ(problem({"--bogus"}, [](core::CommandLine& l) { l.Unknown(); }), "unknown argument '--bogus'");
  // A usage error is an input error too: code that reports input errors reports it.
  EXPECT_THROW(core::ParseImageSize("0x10", "--size"), InputError);
}

// The benchmarks' shared flags are taken by BenchmarkFlags and the rest left to the program.
TEST(CommandLine, BenchmarkFlagsTakeTheSharedFlagsOnly) {
  Argv args({"--json", "--threads", "3", "--views", "4", "--device", "cuda:1", "--field", "f.ply", "--cameras",
             "cameras.json"});
  core::BenchmarkFlags flags;
  std::vector<std::string> left;
  int views = 0;
  EXPECT_TRUE(flags.Parse(args.argc(), args.argv(), [&](core::CommandLine& line) {
    left.push_back(line.argument());
    if (line.Is("--views")) {
      views = static_cast<int>(line.Integer(1));
    } else {
      line.Unknown();
    }
  }));
  EXPECT_TRUE(flags.json);
  EXPECT_EQ(flags.threads, 3);
  EXPECT_EQ(flags.device, "cuda:1");
  EXPECT_EQ(flags.field, "f.ply");
  EXPECT_EQ(flags.cameras, "cameras.json");
  EXPECT_EQ(views, 4);
  EXPECT_EQ(left, (std::vector<std::string>{"--views"}));
  // --field without --cameras, and an argument the benchmark does not know, are usage errors;
  // --help stops the walk.
  const auto own = [](core::CommandLine& line) { line.Unknown(); };
  Argv lone({"--field", "f.ply"});
  EXPECT_THROW(core::BenchmarkFlags().Parse(lone.argc(), lone.argv(), own), core::UsageError);
  Argv unknown({"--json", "--bogus"});
  EXPECT_THROW(core::BenchmarkFlags().Parse(unknown.argc(), unknown.argv(), own), core::UsageError);
  Argv help({"--help", "--bogus"});
  EXPECT_FALSE(core::BenchmarkFlags().Parse(help.argc(), help.argv(), own));
}

}  // namespace
}  // namespace ccgs
