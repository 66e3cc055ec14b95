// The benchmarks on a user's field (--field FIELD.ply --cameras CAMERAS.json): bench_render times
// every camera of the list on the field's own Gaussians and bench_optimizer the training step
// started from them, each reporting the tile-list entries of what it rendered.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "framework/render/rasterizer.h"
#include "framework/scene/camera_list.h"
#include "framework/scene/field_ply.h"

namespace ccgs {
namespace {
namespace fs = std::filesystem;

// stdout of `command` (which must exit 0).
std::string StdoutOf(const std::string& command) {
  std::string out;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return out;
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) out.append(buffer, n);
  EXPECT_EQ(::pclose(pipe), 0) << command;
  return out;
}

// 1200 Gaussians of SH degree 1 on a wall 3 m in front of the cameras, in three labelled strips.
sdk::GaussianField Wall() {
  sdk::GaussianField f;
  f.sh_degree = 1;
  f.identity_dim = 16;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const int n = 1200;
  for (int i = 0; i < n; ++i) {
    const float x = 2.0f * u(rng), y = 1.5f * u(rng);
    f.means.insert(f.means.end(), {x, y, 3.0f + 0.05f * u(rng)});
    f.log_scales.insert(f.log_scales.end(), {-3.0f, -3.0f, -5.0f});
    f.rotations.insert(f.rotations.end(), {1.0f, 0.1f * u(rng), 0.0f, 0.0f});
    f.opacity_logits.push_back(2.0f);
    for (int k = 0; k < 4 * 3; ++k) f.sh.push_back(0.5f * u(rng));
    for (int d = 0; d < 16; ++d) f.identity.push_back(u(rng));
    f.labels.push_back(x < -0.7f ? 1 : x < 0.7f ? 2 : 3);
  }
  return f;
}

std::vector<sdk::Camera> Cameras() {
  std::vector<sdk::Camera> cams;
  for (int v = 0; v < 2; ++v) {
    sdk::Camera c;
    c.width = 96 + 32 * v;
    c.height = 72;
    c.fx = c.fy = 80;
    c.cx = c.width / 2.0;
    c.cy = 36;
    c.cam_to_world[3] = 0.3 * v;  // second camera moved along x
    cams.push_back(c);
  }
  return cams;
}

class BenchOnField : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ccgs_bench_field_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    scene::WriteFieldPly(dir_ / "field.ply", field_);
    scene::FieldPlyOptions plain;
    plain.identity = false;
    scene::WriteFieldPly(dir_ / "plain.ply", field_, plain);
    scene::WriteCameraList(dir_ / "cameras.json", cameras_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Args(const std::string& field) const {
    return " --field " + (dir_ / field).string() + " --cameras " + (dir_ / "cameras.json").string() + " --json";
  }
  fs::path dir_;
  sdk::GaussianField field_ = Wall();
  std::vector<sdk::Camera> cameras_ = Cameras();
};

TEST_F(BenchOnField, RenderTimesEveryCameraAndReportsItsTileEntries) {
  const auto r = nlohmann::json::parse(StdoutOf(std::string(CCGS_BENCH_RENDER) + Args("field.ply") + " --iterations 1"));
  EXPECT_EQ(r["sh_degree"], 1);
  EXPECT_EQ(r["features"], 16);
  ASSERT_EQ(r["results"].size(), cameras_.size());
  for (std::size_t v = 0; v < cameras_.size(); ++v) {
    const auto& e = r["results"][v];
    EXPECT_EQ(e["view"], static_cast<int>(v));
    EXPECT_EQ(e["gaussians"], 1200);
    EXPECT_EQ(e["width"], cameras_[v].width);
    EXPECT_GT(e["forward_ms"].get<double>(), 0.0);
    EXPECT_GT(e["backward_ms"].get<double>(), 0.0);
    // The same Gaussian-tile pairs as rendering the field here from that camera.
    render::ForwardState state;
    std::vector<float> rgb(static_cast<std::size_t>(cameras_[v].width) * cameras_[v].height * 3);
    render::RenderOutputs out;
    out.color = rgb.data();
    render::Forward(core::Device{}, render::RenderCamera::FromSdk(cameras_[v]), render::ViewOf(field_), {}, out,
                    &state);
    EXPECT_GT(state.intersection_count, 1000);
    EXPECT_EQ(e["tile_entries"], state.intersection_count);
  }
  const auto plain = nlohmann::json::parse(StdoutOf(std::string(CCGS_BENCH_RENDER) + Args("plain.ply") + " --iterations 1"));
  EXPECT_EQ(plain["features"], 0);
  EXPECT_EQ(plain["results"].size(), cameras_.size());
}

TEST_F(BenchOnField, OptimizerTimesTheStepStartedFromTheField) {
  const auto r = nlohmann::json::parse(StdoutOf(std::string(CCGS_BENCH_OPTIMIZER) + Args("field.ply") + " --iterations 2"));
  ASSERT_TRUE(r.contains("field"));
  const auto& f = r["field"];
  EXPECT_EQ(f["gaussians"], 1200);
  EXPECT_EQ(f["sh_degree"], 1);
  EXPECT_EQ(f["identity_dim"], 16);
  EXPECT_EQ(f["identity_from_field"], true);
  EXPECT_EQ(f["views"], 2);
  EXPECT_GT(f["tile_entries"].get<std::int64_t>(), 1000);
  EXPECT_GT(f["seconds_per_iteration"].get<double>(), 0.0);
  EXPECT_TRUE(f["ms_per_iteration_by_stage"].contains("backward"));
  EXPECT_FALSE(r.contains("by_count"));
}

TEST_F(BenchOnField, BadCameraListIsAUsageErrorNamingTheFile) {
  const fs::path bad = dir_ / "bad.json";
  FILE* f = std::fopen(bad.c_str(), "w");
  std::fputs("[{\"width\": 8}]", f);
  std::fclose(f);
  const std::string command = std::string(CCGS_BENCH_RENDER) + " --field " + (dir_ / "field.ply").string() +
                              " --cameras " + bad.string() + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char buffer[1024] = {};
  const std::size_t n = std::fread(buffer, 1, sizeof buffer - 1, pipe);
  const int status = ::pclose(pipe);
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_EQ(std::string(buffer, n), "bench_render: " + bad.string() + ": camera 0: 'height' is missing\n");
}

}  // namespace
}  // namespace ccgs
