// ccgs-train end to end: a stage folder of the synthetic test scene is trained by the tool as its
// own process, which must load none of the full build's libraries (the compute core alone).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "framework/scene/field_ply.h"
#include "framework/stages/stage_store.h"
#include "plugins/optimizer_ccgs/test_scene.h"

namespace ccgs::optim {
namespace {
namespace fs = std::filesystem;

struct Result {
  int status = -1;
  std::string out;
};

Result RunCommand(const std::string& command) {
  Result r;
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int s = ::pclose(p);
  r.status = WIFEXITED(s) ? WEXITSTATUS(s) : -1;
  return r;
}

class TrainToolTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ccgs_train_tool_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const auto scene = testing::MakeTestScene(64, 48, 6);
    stages::OptimiserInput in;
    stages::Fingerprint fp;
    fp.Add("scene", "test planes 64x48");
    in.fingerprint = fp.Hex();
    in.fingerprint_parts = fp.parts();
    in.frames.assign(scene.frames.begin(), scene.frames.begin() + 5);
    in.masks.assign(scene.masks.begin(), scene.masks.begin() + 5);
    in.held_out.push_back(scene.frames[5]);
    in.cloud = scene.cloud;
    in.optimiser_plugin = "org.ccgs.optimizer.ccgs";
    in.optimiser_options = {{"iterations", "5000"}, {"device", "cpu"}};  // --set below shortens it
    stages::WriteOptimiserInput(dir_ / "stages", in);
    cloud_points_ = scene.cloud.size();
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  std::size_t cloud_points_ = 0;
};

TEST_F(TrainToolTest, TrainsTheFieldFromTheStageFolderAndScoresTheHeldOutView) {
  const Result r = RunCommand(std::string(CCGS_TRAIN_TOOL) + " " + dir_.string() + " --set iterations=120 --json --quiet");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["iterations"], 120);  // --set overrode the recorded 5000
  EXPECT_EQ(j["device"], "cpu");
  EXPECT_EQ(j["held_out"]["views"], 1);
  EXPECT_GT(j["held_out"]["psnr"].get<double>(), 18.0);  // textured planes after 120 iterations
  const sdk::GaussianField field = scene::ReadFieldPly(dir_ / "field.ply");
  EXPECT_EQ(field.size(), j["gaussians"].get<std::size_t>());
  EXPECT_GT(field.size(), cloud_points_ / 2);
  std::set<sdk::label_t> labels(field.labels.begin(), field.labels.end());
  EXPECT_TRUE(labels.count(1) && labels.count(2) && labels.count(3));  // the three planes' ids
  std::ifstream summary(dir_ / "train_summary.json");
  EXPECT_EQ(nlohmann::json::parse(summary)["gaussians"], j["gaussians"]);
}

TEST_F(TrainToolTest, LoadsOnlyTheComputeCore) {
  const Result r = RunCommand("ldd " + std::string(CCGS_TRAIN_TOOL));
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* lib : {"libopencv", "libOpen3D", "libassimp", "libboost", "libyaml-cpp", "libtinygltf",
                          "libccgs_io.so", "libccgs_plugin", "libccgs_pipeline"}) {
    EXPECT_EQ(r.out.find(lib), std::string::npos) << lib << " is loaded:\n" << r.out;
  }
  EXPECT_NE(r.out.find("libccgs_stages.so"), std::string::npos) << r.out;
}

TEST_F(TrainToolTest, BadInputIsNamed) {
  Result r = RunCommand(std::string(CCGS_TRAIN_TOOL) + " " + dir_.string() + " --set iterations=zero");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("iterations"), std::string::npos) << r.out;
  r = RunCommand(std::string(CCGS_TRAIN_TOOL) + " " + dir_.string() + " --set");
  EXPECT_EQ(r.status, 2) << r.out;
  fs::remove(dir_ / "stages" / "optimise_input" / "cloud.labels.i32");
  r = RunCommand(std::string(CCGS_TRAIN_TOOL) + " " + dir_.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("cloud.labels.i32: missing"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir_ / "field.ply"));  // nothing written
}

}  // namespace
}  // namespace ccgs::optim
