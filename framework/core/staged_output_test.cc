// core::StagedOutput: the output folder as one transaction (see staged_output.h).
#include "framework/core/staged_output.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "framework/core/check.h"
#include "framework/core/log.h"

namespace fs = std::filesystem;
using namespace ccgs;

namespace {

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

class StagedOutputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ccgs_staged_output_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    previous_sink_ = core::SetLogSink([this](core::LogLevel, const std::string& m) { warnings_.push_back(m); });
  }
  void TearDown() override {
    core::SetLogSink(previous_sink_);
    fs::remove_all(dir_);
  }
  std::vector<std::string> Entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
  fs::path dir_;
  std::vector<std::string> warnings_;
  core::LogSink previous_sink_;
};

TEST_F(StagedOutputTest, TheOutputChangesOnlyAtCommitAndAsAWhole) {
  const fs::path out = dir_ / "out";
  {
    core::StagedOutput staged(out, "test");
    std::ofstream(staged.path() / "a.txt") << "first";
    std::ofstream(staged.path() / "old_only.txt") << "x";
    EXPECT_FALSE(fs::exists(out));
    staged.Commit();
  }
  EXPECT_EQ(Read(out / "a.txt"), "first");
  {
    core::StagedOutput staged(out, "test");
    std::ofstream(staged.path() / "a.txt") << "second";
    EXPECT_EQ(Read(out / "a.txt"), "first");  // untouched until the commit
    staged.Commit();
  }
  EXPECT_EQ(Read(out / "a.txt"), "second");
  EXPECT_FALSE(fs::exists(out / "old_only.txt"));  // replaced as a whole
  EXPECT_EQ(Entries(), (std::vector<std::string>{"out"}));
}

TEST_F(StagedOutputTest, WithoutACommitNothingChangesAndTheStagingFolderGoes) {
  const fs::path out = dir_ / "out";
  {
    core::StagedOutput staged(out, "test");
    std::ofstream(staged.path() / "a.txt") << "first";
    staged.Commit();
  }
  {
    core::StagedOutput staged(out, "test");
    std::ofstream(staged.path() / "a.txt") << "failed";
  }
  EXPECT_EQ(Read(out / "a.txt"), "first");
  EXPECT_EQ(Entries(), (std::vector<std::string>{"out"}));
}

TEST_F(StagedOutputTest, ASecondWriterFailsAtOnceNamingThePid) {
  const fs::path out = dir_ / "out";
  core::StagedOutput first(out, "test");
  try {
    core::StagedOutput second(out, "test");
    FAIL() << "the second writer got the lock";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), out.string() + ": another ccgs process (pid " + std::to_string(::getpid()) +
                                         ") is writing this output; wait for it to finish or choose another output");
  }
}

TEST_F(StagedOutputTest, LeftoversOfAKilledWriterAreRemovedAndNamed) {
  const fs::path out = dir_ / "out";
  fs::create_directories(dir_ / ".out.staging-999999");
  std::ofstream(dir_ / ".out.staging-999999" / "half.ply") << "half";
  {
    core::StagedOutput staged(out, "test");
    staged.Commit();
  }
  EXPECT_EQ(Entries(), (std::vector<std::string>{"out"}));
  ASSERT_EQ(warnings_.size(), 1u);
  EXPECT_EQ(warnings_[0], out.string() + ": removed .out.staging-999999, left by an interrupted run (pid 999999)");
}

TEST_F(StagedOutputTest, APreviousOutputMovedAsideByAKilledWriterIsRestored) {
  const fs::path out = dir_ / "out";
  fs::create_directories(dir_ / ".out.previous-999999");
  std::ofstream(dir_ / ".out.previous-999999" / "a.txt") << "complete";
  std::ofstream(dir_ / ".out.previous-999999" / core::StagedOutput::kMarkerName) << "x";
  { core::StagedOutput staged(out, "test"); }  // no commit: the restored output stays
  EXPECT_EQ(Read(out / "a.txt"), "complete");
  EXPECT_EQ(Entries(), (std::vector<std::string>{"out"}));
}

TEST_F(StagedOutputTest, AFolderCcgsDidNotWriteIsNeverReplaced) {
  const fs::path out = dir_ / "home";
  fs::create_directories(out);
  std::ofstream(out / "notes.txt") << "mine";
  EXPECT_THROW(core::StagedOutput(out, "test"), InputError);
  std::ofstream(dir_ / "file") << "x";
  EXPECT_THROW(core::StagedOutput(dir_ / "file", "test"), InputError);
  fs::create_directories(dir_ / "empty");
  EXPECT_NO_THROW(core::StagedOutput(dir_ / "empty", "test").Commit());
  EXPECT_EQ(Read(out / "notes.txt"), "mine");
}

TEST_F(StagedOutputTest, ADatasetAndAResultNeverReplaceEachOther) {
  using Contents = core::StagedOutput::Contents;
  const fs::path dataset = dir_ / "scene", result = dir_ / "result", old = dir_ / "old";
  {
    core::StagedOutput staged(dataset, "generate", Contents::kDataset);
    std::ofstream(staged.path() / "rgb.png") << "frame";
    staged.Commit();
  }
  EXPECT_TRUE(fs::exists(dataset / core::StagedOutput::kDatasetMarkerName));
  EXPECT_FALSE(fs::exists(dataset / core::StagedOutput::kMarkerName));
  EXPECT_TRUE(core::IsGeneratedDataset(dataset));
  EXPECT_FALSE(core::IsReplaceableOutput(dataset));
  EXPECT_TRUE(core::IsReplaceableOutput(dataset, Contents::kDataset));
  EXPECT_THROW(core::StagedOutput(dataset, "run"), InputError);
  EXPECT_NO_THROW(core::StagedOutput(dataset, "generate", Contents::kDataset).Commit());
  { core::StagedOutput(result, "run").Commit(); }
  EXPECT_THROW(core::StagedOutput(result, "generate", Contents::kDataset), InputError);
  // A dataset generated before datasets had their own marker carries the result marker saying so.
  fs::create_directories(old);
  std::ofstream(old / core::StagedOutput::kMarkerName) << "written by ccgs generate\n";
  std::ofstream(old / "rgb.png") << "frame";
  EXPECT_THROW(core::StagedOutput(old, "run"), InputError);
  EXPECT_NO_THROW(core::StagedOutput(old, "generate", Contents::kDataset).Commit());
  EXPECT_FALSE(fs::exists(old / "rgb.png"));
}

TEST_F(StagedOutputTest, APartialResultCanBeKeptAside) {
  const fs::path out = dir_ / "out";
  {
    core::StagedOutput staged(out, "test");
    std::ofstream(staged.path() / "a.txt") << "first";
    staged.Commit();
  }
  {
    core::StagedOutput staged(out, "test");
    std::ofstream(staged.path() / "a.txt") << "partial";
    EXPECT_EQ(staged.KeepAs(dir_ / "out.partial"), dir_ / "out.partial");
  }
  EXPECT_EQ(Read(out / "a.txt"), "first");
  EXPECT_EQ(Read(dir_ / "out.partial" / "a.txt"), "partial");
}

}  // namespace
