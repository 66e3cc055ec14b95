#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <string>
#include <vector>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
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

TEST(AtomicFileSet, AKilledCommitIsFinishedByTheNextReader) {
  const fs::path dir = fs::temp_directory_path() / ("ccgs_core_test_fileset_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "a.ply") << "old a";
  std::ofstream(dir / "a.json") << "old b";
  {
    core::AtomicFileSet files(dir / ".a.commit");
    std::ofstream(files.Stage(dir / "a.ply")) << "new a";
    files.Remove(dir / "a.json");
    files.Commit();
  }
  EXPECT_TRUE(fs::exists(dir / "a.ply"));
  EXPECT_FALSE(fs::exists(dir / "a.json"));
  EXPECT_FALSE(fs::exists(dir / ".a.commit"));
  // What a writer killed right after writing its journal leaves: the journal and one temporary
  // already moved, the other not.
  std::ofstream(dir / ".a.tmp-1-0.ply") << "newer a";
  std::ofstream(dir / "a.json") << "newer b";
  std::ofstream(dir / ".a.commit") << "rename\t.a.tmp-1-0.ply\ta.ply\nrename\t.a.tmp-1-1.json\ta.json\n";
  core::CompleteFileSet(dir / ".a.commit");
  std::ifstream a(dir / "a.ply"), b(dir / "a.json");
  std::string ta, tb;
  std::getline(a, ta);
  std::getline(b, tb);
  EXPECT_EQ(ta, "newer a");
  EXPECT_EQ(tb, "newer b");
  EXPECT_FALSE(fs::exists(dir / ".a.commit"));
  EXPECT_FALSE(fs::exists(dir / ".a.tmp-1-0.ply"));
  // A temporary of a process that is gone is removed; one of a live process is not.
  std::ofstream(dir / ".a.tmp-999999999-0.ply") << "stale";
  std::ofstream(dir / (".a.tmp-" + std::to_string(::getpid()) + "-7.ply")) << "mine";
  EXPECT_EQ(core::RemoveStaleTemporaries(dir / "a.ply"), 1);
  EXPECT_TRUE(fs::exists(dir / (".a.tmp-" + std::to_string(::getpid()) + "-7.ply")));
  fs::remove_all(dir);
}
