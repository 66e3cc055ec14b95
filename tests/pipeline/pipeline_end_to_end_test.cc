// `ccgs run` on a generated room with the in-tree plugins, as a user runs it: checks the outputs'
// contents (consistent masks against ground truth, P^s, the field file, summary.json) and that a
// failing run leaves nothing half-written.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <sstream>
#include <iomanip>
#include <cmath>
#include <array>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "framework/core/device.h"
#include "framework/eval/mask_metrics.h"
#include "framework/io/dataset.h"
#include "framework/io/image_io.h"
#include "framework/io/ply.h"
#include "framework/scene/field_from_point_cloud.h"
#include "framework/scene/field_ply.h"
#include "framework/synth/generate.h"
#include "tests/support/run_command.h"

namespace fs = std::filesystem;
using namespace ccgs;

namespace {

using Outcome = test_support::CommandOutcome;

Outcome RunTool(const std::string& arguments) { return test_support::RunCommand(std::string(CCGS_TOOL) + " " + arguments); }

// x -> s R x + t with R about the axis (1, 2, 2) / 3 by 0.9 rad.
constexpr double kScale = 0.37;
constexpr std::array<double, 3> kTranslation = {2.5, -1.25, 0.75};
std::array<double, 9> Rotation() {
  const double x = 1.0 / 3, y = 2.0 / 3, z = 2.0 / 3, a = 0.9;
  const double c = std::cos(a), s = std::sin(a), k = 1 - c;
  return {c + x * x * k,     x * y * k - z * s, x * z * k + y * s, y * x * k + z * s, c + y * y * k,
          y * z * k - x * s, z * x * k - y * s, z * y * k + x * s, c + z * z * k};
}

// The inverse similarity: the reconstruction's frame from the ground truth's.
std::array<double, 3> ToReconstruction(const std::array<double, 3>& p) {
  const auto r = Rotation();
  std::array<double, 3> d = {p[0] - kTranslation[0], p[1] - kTranslation[1], p[2] - kTranslation[2]}, out{};
  for (int a = 0; a < 3; ++a) out[a] = (r[a] * d[0] + r[3 + a] * d[1] + r[6 + a] * d[2]) / kScale;  // R^T d / s
  return out;
}

class PipelineEndToEnd : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One folder per process: ctest runs the cases of this suite in parallel processes.
    dir_ = fs::temp_directory_path() / ("ccgs_pipeline_e2e_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    synth::GenerateOptions options;
    options.frames = 16;
    options.width = 128;
    options.height = 96;
    synth::GenerateRoom(options, (dir_ / "scene").string());
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string Config(const std::string& optimizer_options, const std::string& output = "result") {
    return "dataset: {path: scene, test_every: 8}\n"
           "output: " + output + "\n"
           "segmenter:\n  plugin: org.ccgs.segmenter.noisy_gt\n  options: {gt_dir: " +
           (dir_ / "scene").string() +
           "}\n"
           "pointmap: {plugin: org.ccgs.pointmap.depth}\n"
           "associator: {plugin: org.ccgs.associator.pointmap}\n"
           "optimizer:\n  plugin: org.ccgs.optimizer.ccgs\n  options: {" +
           optimizer_options + "}\n";
  }
  static fs::path dir_;
};
fs::path PipelineEndToEnd::dir_;

}  // namespace

TEST_F(PipelineEndToEnd, RunWritesConsistentMasksCloudFieldAndSummary) {
  const fs::path config = dir_ / "scene.yaml";
  std::ofstream(config) << Config("iterations: 150, max_initial_gaussians: 20000, device: cpu");
  const Outcome o = RunTool("run --quiet --json " + config.string());
  ASSERT_EQ(o.exit_code, 0) << o.err;

  const auto summary = nlohmann::json::parse(o.out);
  std::vector<std::string> stages;
  for (const auto& s : summary["stages"]) stages.push_back(s["stage"]);
  EXPECT_EQ(stages, (std::vector<std::string>{"load", "segment", "pointmap", "associate", "optimise", "up", "clean", "write"}));
  // The generated room is z-up; the run finds it and records it beside the field.
  EXPECT_NE(summary["stages"][5]["brief"].get<std::string>().find("up +z"), std::string::npos) << summary["stages"][5].dump();
  scene::FieldMetadata metadata;
  scene::ReadFieldPly(dir_ / "result" / "field.ply", &metadata);
  ASSERT_TRUE(metadata.up.has_value());
  EXPECT_EQ(metadata.up->Name(), "+z");
  EXPECT_EQ(summary["stages"][0]["figures"]["frames"], 14);  // 16 frames, 0 and 8 held out
  const fs::path result = dir_ / "result";
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(result / "summary.json"))["stages"].size(), stages.size());

  // Consistent masks: one id image per training frame, scored against the generator's ground truth.
  io::DatasetOptions options;
  options.path = (dir_ / "scene").string();
  options.test_every = 8;
  const auto dataset = io::OpenDataset(options);
  eval::MaskMetricAccumulator accumulator;
  int images = 0;
  for (int i : dataset->FrameIndices(io::Split::kTrain)) {
    const fs::path mask = result / "masks" / (dataset->FilesAt(i).name + ".png");
    ASSERT_TRUE(fs::exists(mask)) << mask;
    ASSERT_TRUE(fs::exists(result / "masks" / "preview" / (dataset->FilesAt(i).name + ".png")));
    accumulator.AddView(io::ReadLabelPng(mask), dataset->LoadInstanceMasks(i).labels);
    ++images;
  }
  EXPECT_EQ(images, 14);
  const eval::MaskScores scores = accumulator.Finish();
  // Noisy per-frame ids made consistent: the multi-view score stays close to the per-view one.
  EXPECT_GT(scores.miou_m, 0.4) << "mIoU_s " << scores.miou_s;
  EXPECT_LT(scores.miou_s - scores.miou_m, 0.15);

  // P^s carries labels that exist in the consistent masks.
  const sdk::SegmentedPointCloud cloud = io::ReadSegmentedPointCloudPly(result / "segmented_cloud.ply");
  ASSERT_GT(cloud.size(), 1000u);
  std::set<sdk::label_t> cloud_labels(cloud.labels.begin(), cloud.labels.end());
  EXPECT_GE(cloud_labels.size(), 5u);

  // The field: labelled Gaussians whose labels come from P^s.
  const sdk::GaussianField field = scene::ReadFieldPly(result / "field.ply");
  ASSERT_GT(field.size(), 500u);
  std::set<sdk::label_t> field_labels(field.labels.begin(), field.labels.end());
  EXPECT_GE(field_labels.size(), 5u);
  for (sdk::label_t l : field_labels) {
    if (l != sdk::kNoObject) {
      EXPECT_TRUE(cloud_labels.count(l)) << "field label " << l << " not in P^s";
    }
  }
}

TEST_F(PipelineEndToEnd, OutOfRangeIntegerIsRefusedNamingLineKeyAndRange) {
  const fs::path config = dir_ / "huge.yaml";
  fs::remove_all(dir_ / "result_huge");
  std::ofstream(config) << Config("iterations: 99999999999", "result_huge");
  const Outcome o = RunTool("run --quiet " + config.string());
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_EQ(o.err, "error: " + config.string() + ":10: 'optimizer.options.iterations' must be an integer in "
                   "[1, 10000000], got '99999999999' (plugin org.ccgs.optimizer.ccgs)\n");
  EXPECT_FALSE(fs::exists(dir_ / "result_huge" / "summary.json"));
}

TEST_F(PipelineEndToEnd, BadOptionFailsFastNamingItAndWritesNothing) {
  const fs::path config = dir_ / "bad.yaml";
  fs::remove_all(dir_ / "result_bad");
  std::ofstream(config) << Config("iteratoins: 10", "result_bad");
  const Outcome o = RunTool("run --quiet " + config.string());
  EXPECT_EQ(o.exit_code, 1);
  // Named with the config's file, line and key, before any plugin is created.
  EXPECT_EQ(o.err.rfind("error: " + config.string() + ":10: 'optimizer.options.iteratoins' is not an option of "
                        "org.ccgs.optimizer.ccgs (its options: iterations, device, seed,", 0), 0u)
      << o.err;
  EXPECT_NE(o.err.find("progress_interval); did you mean 'iterations'? (plugin org.ccgs.optimizer.ccgs)\n"),
            std::string::npos)
      << o.err;
  EXPECT_FALSE(fs::exists(dir_ / "result_bad" / "field.ply"));
  EXPECT_FALSE(fs::exists(dir_ / "result_bad" / "summary.json"));
}

TEST_F(PipelineEndToEnd, MissingDatasetNamesTheFolder) {
  const fs::path config = dir_ / "missing.yaml";
  std::ofstream(config) << "dataset: no_such_folder\noutput: out\n";
  const Outcome o = RunTool("run " + config.string());
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_NE(o.err.find("no_such_folder"), std::string::npos) << o.err;
}

TEST_F(PipelineEndToEnd, DeviceFlagOverridesTheConfigAndAnUnusableDeviceFailsFirst) {
  const fs::path config = dir_ / "device.yaml";
  fs::remove_all(dir_ / "result_device");
  std::ofstream(config) << Config("iterations: 10, device: cpu", "result_device");
  // A device that does not exist here (one past the GPUs this machine has, or "gpu"): refused before
  // any stage runs, naming the value, and nothing is written.
  const std::string missing = "cuda:" + std::to_string(core::CudaDeviceCount());
  for (const std::string& device : {missing, std::string("gpu")}) {
    const Outcome o = RunTool("run --quiet --device " + device + " " + config.string());
    EXPECT_EQ(o.exit_code, 1) << device;
    EXPECT_NE(o.err.find("device"), std::string::npos) << o.err;
    EXPECT_NE(o.err.find("'" + device + "'"), std::string::npos) << o.err;
    EXPECT_FALSE(fs::exists(dir_ / "result_device" / "summary.json"));
  }
}

TEST_F(PipelineEndToEnd, BothPresetsRunAndSayWhichRan) {
  for (const std::string preset : {"paper", "ccgs"}) {
    const fs::path config = dir_ / ("preset_" + preset + ".yaml");
    std::ofstream(config) << "preset: " << preset << "\n"
                          << Config("iterations: 30, device: cpu", "result_" + preset);
    const Outcome o = RunTool("run --quiet --json " + config.string());
    ASSERT_EQ(o.exit_code, 0) << preset << ": " << o.err;
    const auto summary = nlohmann::json::parse(o.out);
    EXPECT_EQ(summary["preset"], preset);
    std::string association;
    for (const auto& s : summary["stages"]) {
      if (s["stage"] == "associate") association = s["brief"];
    }
    // The paper matches consecutive frames; ccgs matches against the accumulated field.
    EXPECT_NE(association.find(preset == "paper" ? "adjacent frames" : "accumulated field"), std::string::npos)
        << preset << ": " << association;
    EXPECT_TRUE(fs::exists(dir_ / ("result_" + preset) / "field.ply"));
  }
}

TEST_F(PipelineEndToEnd, AblateRunsTable3InBothPresetsWithTheKSweepAndAveragesScenes) {
  const fs::path config = dir_ / "ablate.yaml";
  std::ofstream(config) << Config("iterations: 2, device: cpu", "result_ablate");
  const Outcome o = RunTool("ablate --quiet --json --iterations 2 --plane-knn 6 " + config.string());
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const auto table = nlohmann::json::parse(o.out);
  std::vector<std::string> labels, presets;
  for (const auto& r : table["rows"]) {
    labels.push_back(r["label"]);
    presets.push_back(r["preset"]);
    EXPECT_TRUE(r.contains("miou_3d") && r.contains("chamfer") && r.contains("miou_m")) << r.dump();
  }
  EXPECT_EQ(labels, (std::vector<std::string>{"paper: baseline (video2d assoc.)", "paper: +pointmap association",
                                              "paper: +plane regularisation", "paper: +split projection",
                                              "ccgs: baseline (video2d assoc.)", "ccgs: +pointmap association",
                                              "ccgs: +plane regularisation", "ccgs: +split projection",
                                              "ccgs: +split projection, k = 6"}));
  EXPECT_EQ(table["rows"][8]["plane_knn"], 6);
  EXPECT_TRUE(fs::exists(dir_ / "result_ablate" / "ablate" / "report.html"));

  // Two scenes (the same room twice): one averaged row per run, each the mean of its scene rows.
  const std::string scene = (dir_ / "scene").string();
  const Outcome two = RunTool("ablate --quiet --json --iterations 2 --presets ccgs --scenes " + scene + "," + scene +
                                  " " + config.string());
  ASSERT_EQ(two.exit_code, 0) << two.err;
  const auto averaged = nlohmann::json::parse(two.out);
  ASSERT_EQ(averaged["rows"].size(), 4u);
  ASSERT_EQ(averaged["scene_rows"].size(), 8u);
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& mean = averaged["rows"][i];
    EXPECT_EQ(mean["scenes"], 2);
    const double a = averaged["scene_rows"][2 * i]["psnr"], b = averaged["scene_rows"][2 * i + 1]["psnr"];
    EXPECT_NEAR(mean["psnr"].get<double>(), (a + b) / 2, 1e-9 * (a + b));
  }
  const Outcome bad = RunTool("ablate --presets fast " + config.string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--presets: expected 'paper'"), std::string::npos) << bad.err;
}

// `ccgs eval field --align`: a field and camera poses in a frame of their own (scaled, turned and
// moved, as a DUSt3R or COLMAP reconstruction is) are brought back into the ground truth's frame
// before mIoU_3D and Chamfer, and the similarity is reported.
TEST(EvalAlign, RecoversAKnownSimilarityAndScoresTheFieldInTheGroundTruthFrame) {
  const fs::path dir = fs::temp_directory_path() / ("ccgs_eval_align_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  synth::GenerateOptions options;
  options.frames = 8;
  options.width = 64;
  options.height = 48;
  options.gt_point_density = 400;
  synth::GenerateRoom(options, (dir / "room").string());

  // The reconstruction: the same frames with poses in its own frame, and a field made from the
  // ground-truth points carried into that frame.
  fs::copy(dir / "room", dir / "reconstruction", fs::copy_options::recursive);
  std::ifstream traj(dir / "room" / "traj_w_c.txt");
  std::ofstream moved(dir / "reconstruction" / "traj_w_c.txt");
  const auto r = Rotation();
  for (std::string line; std::getline(traj, line);) {
    std::istringstream in(line);
    std::array<double, 16> m{};
    for (double& v : m) in >> v;
    const auto centre = ToReconstruction({m[3], m[7], m[11]});
    std::array<double, 16> out = m;
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        out[a * 4 + b] = r[a] * m[b] + r[3 + a] * m[4 + b] + r[6 + a] * m[8 + b];  // R^T * rotation
      }
      out[a * 4 + 3] = centre[a];
    }
    for (int k = 0; k < 16; ++k) moved << (k ? " " : "") << std::setprecision(17) << out[k];
    moved << "\n";
  }
  moved.close();
  sdk::SegmentedPointCloud cloud = io::ReadSegmentedPointCloudPly(dir / "room" / "gt_point_cloud.ply");
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto p = ToReconstruction({cloud.xyz[i * 3], cloud.xyz[i * 3 + 1], cloud.xyz[i * 3 + 2]});
    for (int a = 0; a < 3; ++a) cloud.xyz[i * 3 + a] = static_cast<float>(p[a]);
  }
  scene::WriteFieldPly(dir / "field.ply", scene::FieldFromPointCloud(cloud, 0.01f));

  const std::string eval = "eval field --json " + (dir / "field.ply").string() + " --dataset " + (dir / "room").string();
  const Outcome plain = RunTool(eval);
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  // --background: the colour behind the field in the held-out views; said in the JSON, and it
  // changes what is scored where the field leaves the background showing.
  const Outcome white = RunTool(eval + " --background 1");
  ASSERT_EQ(white.exit_code, 0) << white.err;
  const auto w = nlohmann::json::parse(white.out);
  EXPECT_EQ(w["background"], nlohmann::json::parse("[1.0, 1.0, 1.0]"));
  EXPECT_EQ(nlohmann::json::parse(plain.out)["background"], nlohmann::json::parse("[0.0, 0.0, 0.0]"));
  EXPECT_NE(w["psnr"].get<double>(), nlohmann::json::parse(plain.out)["psnr"].get<double>());
  const Outcome bad_background = RunTool(eval + " --background 0.2,1.5,0");
  EXPECT_EQ(bad_background.exit_code, 2);
  EXPECT_NE(bad_background.err.find("--background '0.2,1.5,0': expected a grey level or R,G,B, each between 0 and 1"),
            std::string::npos)
      << bad_background.err;
  const Outcome aligned = RunTool(eval + " --align " + (dir / "reconstruction").string());
  ASSERT_EQ(aligned.exit_code, 0) << aligned.err;
  const auto a = nlohmann::json::parse(aligned.out);
  const auto& t = a["alignment"];
  EXPECT_EQ(t["pairs"], 8);
  EXPECT_NEAR(t["scale"].get<double>(), kScale, 1e-3);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(t["rotation"][k].get<double>(), r[k], 1e-3) << k;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(t["translation"][k].get<double>(), kTranslation[k], 1e-3) << k;
  EXPECT_LT(t["rms"].get<double>(), 1e-4);
  // Unaligned, the field lies metres away from the ground truth; aligned, on it.
  const auto p = nlohmann::json::parse(plain.out);
  EXPECT_GT(p["chamfer"].get<double>(), 0.5);
  EXPECT_LT(a["chamfer"].get<double>(), 1e-3);
  EXPECT_GT(a["miou_3d"].get<double>(), 99.0);
  EXPECT_LT(p["miou_3d"].get<double>(), 50.0);

  // Too few frames in common (a two-frame sequence): the error names both folders.
  options.frames = 2;
  synth::GenerateRoom(options, (dir / "short").string());
  const Outcome few = RunTool(eval + " --align " + (dir / "short").string());
  EXPECT_EQ(few.exit_code, 1);
  EXPECT_NE(few.err.find("--align " + (dir / "short").string() + ": only 2 of its 2 frames have a frame of the "
                         "same name in " + (dir / "room").string() + " (at least 3 are needed)"),
            std::string::npos)
      << few.err;
  fs::remove_all(dir);
}
