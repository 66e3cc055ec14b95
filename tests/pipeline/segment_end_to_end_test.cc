// `ccgs segment` as a user runs it on a field trained elsewhere: a field is trained on a generated
// room with the identity terms off and its segmentation columns stripped (a plain 3DGS PLY), then
// segmented from noisy per-frame masks and scored on held-out views and the 3D ground truth.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "framework/scene/field_ply.h"
#include "framework/synth/generate.h"
#include "tests/support/run_command.h"
#include "tests/support/field_expectations.h"

namespace fs = std::filesystem;
using namespace ccgs;

namespace {

using Outcome = test_support::CommandOutcome;

Outcome RunTool(const std::string& arguments) { return test_support::RunCommand(std::string(CCGS_TOOL) + " " + arguments); }

// The newest modification time of the tool and the libraries and plugins beside it, as a string:
// the trained field below is remade when any of them changes.
std::string BuildStamp() {
  const fs::path tool(CCGS_TOOL);
  auto newest = fs::last_write_time(tool);
  const fs::path lib = tool.parent_path().parent_path() / "lib";
  if (fs::is_directory(lib)) {
    for (const auto& entry : fs::recursive_directory_iterator(lib))
      if (entry.is_regular_file()) newest = std::max(newest, entry.last_write_time());
  }
  return std::to_string(newest.time_since_epoch().count());
}

// Trains the field every test here segments, into `dir`: a generated room, and a field trained on
// it without the identity terms (L_2d and L_3d off) with its segmentation columns stripped.
void TrainFixture(const fs::path& dir) {
  synth::GenerateOptions options;
  options.frames = 16;
  options.width = 128;
  options.height = 96;
  synth::GenerateRoom(options, (dir / "scene").string());
  std::ofstream(dir / "train.yaml")
      << "dataset: {path: scene, test_every: 8}\n"
         "output: trained\n"
         "segmenter:\n  plugin: org.ccgs.segmenter.noisy_gt\n  options: {gt_dir: "
      << (dir / "scene").string()
      << "}\n"
         "pointmap: {plugin: org.ccgs.pointmap.depth}\n"
         "associator: {plugin: org.ccgs.associator.pointmap}\n"
         "optimizer:\n  plugin: org.ccgs.optimizer.ccgs\n"
         "  options: {iterations: 300, max_initial_gaussians: 20000, device: cpu, w_2d: 0, w_3d: 0}\n";
  const Outcome trained = RunTool("run --quiet --json " + (dir / "train.yaml").string());
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
  // What another trainer hands over: the 3DGS columns only.
  sdk::GaussianField field = scene::ReadFieldPly(dir / "trained" / "field.ply");
  field.labels.assign(field.size(), sdk::kNoObject);
  field.identity.clear();
  field.identity_dim = 0;
  field.classifier_weights.clear();
  field.classifier_bias.clear();
  field.class_labels.clear();
  scene::WriteFieldPly(dir / "splat.ply", field, {false, false});
}

// The folder holding the room (`scene/`) and the stripped field (`splat.ply`), trained once per
// build: ctest runs each test in a process of its own, and the training is most of this suite's
// time (under the sanitizers minutes). The first process trains while holding a lock; the others
// wait for it and read the same files, which no test writes to.
fs::path SharedFixture() {
  const fs::path root = fs::path(CCGS_TOOL).parent_path().parent_path() / "test-fixtures" / "segment_e2e";
  fs::create_directories(root);
  const int lock = ::open((root / "lock").c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
  EXPECT_GE(lock, 0) << root / "lock";
  if (lock >= 0) ::flock(lock, LOCK_EX);
  const std::string stamp = BuildStamp();
  std::string have;
  std::getline(std::ifstream(root / "stamp"), have);
  if (have != stamp || !fs::exists(root / "data" / "splat.ply")) {
    fs::remove(root / "stamp");
    fs::remove_all(root / "data");
    const fs::path making = root / ("making." + std::to_string(::getpid()));
    fs::remove_all(making);
    fs::create_directories(making);
    TrainFixture(making);
    if (fs::exists(making / "splat.ply")) {
      fs::rename(making, root / "data");
      std::ofstream(root / "stamp") << stamp << "\n";
    } else {
      fs::remove_all(making);
    }
  }
  if (lock >= 0) ::close(lock);  // releases the lock
  return root / "data";
}

class SegmentEndToEnd : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("ccgs_segment_e2e_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const fs::path fixture = SharedFixture();
    ASSERT_TRUE(fs::exists(fixture / "splat.ply")) << "the fixture's training failed";
    // The tests address the room and the field as dir_/scene and dir_/splat.ply.
    fs::create_directory_symlink(fixture / "scene", dir_ / "scene");
    fs::create_symlink(fixture / "splat.ply", dir_ / "splat.ply");
    field_ = scene::ReadFieldPly(dir_ / "splat.ply");
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::string Segment(const std::string& extra, const std::string& out) {
    return "segment --quiet --json " + (dir_ / "splat.ply").string() + " --dataset " + (dir_ / "scene").string() +
           " --segmenter noisy_gt --segmenter-option gt_dir=" + (dir_ / "scene").string() +
           " --test-every 8 --export ply --out " + (dir_ / out).string() + " " + extra;
  }
  static nlohmann::json Scores(const fs::path& field) {
    const Outcome o =
        RunTool("eval field --json " + field.string() + " --dataset " + (dir_ / "scene").string() + " --test-every 8");
    EXPECT_EQ(o.exit_code, 0) << o.err;
    return o.exit_code == 0 ? nlohmann::json::parse(o.out) : nlohmann::json::object();
  }

  static fs::path dir_;
  static sdk::GaussianField field_;
};
fs::path SegmentEndToEnd::dir_;
sdk::GaussianField SegmentEndToEnd::field_;

const nlohmann::json* Stage(const nlohmann::json& summary, const std::string& name) {
  for (const auto& s : summary["stages"])
    if (s["stage"] == name) return &s;
  return nullptr;
}

}  // namespace

TEST_F(SegmentEndToEnd, LabelsAFieldTrainedWithoutIdentityLeavingItsGeometry) {
  const Outcome o = RunTool(Segment("", "seg"));
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const auto summary = nlohmann::json::parse(o.out);
  const nlohmann::json* lift = Stage(summary, "optimise");
  ASSERT_NE(lift, nullptr);
  EXPECT_EQ((*lift)["plugin"], "org.ccgs.optimizer.lift");
  EXPECT_EQ((*Stage(summary, "pointmap"))["plugin"], "org.ccgs.pointmap.depth");  // the room has depth
  const auto& figures = (*lift)["figures"];
  const double n = figures["gaussians"];
  EXPECT_EQ(n, static_cast<double>(field_.size()));
  EXPECT_EQ(figures["views"], 14);
  // Every Gaussian is in exactly one count; most are labelled.
  EXPECT_EQ(figures["labelled"].get<double>() + figures["ambiguous"].get<double>() + figures["weak"].get<double>() +
                figures["background"].get<double>() + figures["unseen"].get<double>(),
            n);
  EXPECT_GT(figures["labelled"].get<double>(), 0.8 * n);
  EXPECT_GE(figures["classes"].get<double>(), 8);
  // P^s weighed in: its labelled points, and most Gaussians near some of them.
  EXPECT_GT(figures["cloud_points"].get<double>(), 1000);
  EXPECT_GT(figures["cloud_supported"].get<double>(), 0.8 * n);
  EXPECT_GT(figures["cloud_radius"].get<double>(), 0);

  // Geometry and colour bit for bit; labels and identity from the vote.
  const sdk::GaussianField seg = scene::ReadFieldPly(dir_ / "seg" / "field.ply");
  test::ExpectSameGeometryAndColour(seg, field_);
  EXPECT_EQ(seg.identity_dim, 16);
  EXPECT_EQ(seg.class_labels.size(), static_cast<std::size_t>(figures["classes"].get<double>()));
  std::set<sdk::label_t> labels(seg.labels.begin(), seg.labels.end());
  EXPECT_GE(labels.size(), 8u);
  EXPECT_TRUE(fs::exists(dir_ / "seg" / "scene.yaml"));
  EXPECT_TRUE(fs::exists(dir_ / "seg" / "report.html"));
  EXPECT_TRUE(fs::is_directory(dir_ / "seg" / "masks"));
  EXPECT_TRUE(fs::is_directory(dir_ / "seg" / "export"));

  // Scored on the two held-out views and the room's labelled point cloud.
  const nlohmann::json scores = Scores(dir_ / "seg" / "field.ply");
  EXPECT_GT(scores.value("miou_m", 0.0), 50.0) << scores.dump();
  EXPECT_GT(scores.value("miou_3d", 0.0), 40.0) << scores.dump();
  // Without P^s (the views alone) the 3D labels are worse: the vote gives a Gaussian near a
  // surface to whatever lies in front of or behind it in the views.
  const Outcome views_only = RunTool(Segment("--w-3d 0", "seg_views_only"));
  ASSERT_EQ(views_only.exit_code, 0) << views_only.err;
  EXPECT_EQ((*Stage(nlohmann::json::parse(views_only.out), "optimise"))["figures"]["cloud_points"], 0);
  const nlohmann::json views_only_scores = Scores(dir_ / "seg_views_only" / "field.ply");
  RecordProperty("miou_3d", std::to_string(scores.value("miou_3d", 0.0)));
  RecordProperty("miou_3d_views_only", std::to_string(views_only_scores.value("miou_3d", 0.0)));
  EXPECT_GT(scores.value("miou_3d", 0.0), views_only_scores.value("miou_3d", 100.0) + 1.0)
      << scores.dump() << " against " << views_only_scores.dump();
  // The written scene config repeats the run (from a copy: a config inside the output it names is
  // refused, since the run would replace it).
  fs::copy_file(dir_ / "seg" / "scene.yaml", dir_ / "seg_again.yaml", fs::copy_options::overwrite_existing);
  const Outcome again = RunTool("run --quiet --json " + (dir_ / "seg_again.yaml").string());
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(scene::ReadFieldPly(dir_ / "seg" / "field.ply").labels, seg.labels);
}

TEST_F(SegmentEndToEnd, RefineTrainsTheIdentitiesLeavingTheGeometry) {
  const Outcome o = RunTool(Segment("--refine --refine-iterations 40", "seg_refine"));
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const auto summary = nlohmann::json::parse(o.out);
  const nlohmann::json* lift = Stage(summary, "optimise");
  ASSERT_NE(lift, nullptr);
  const auto& figures = (*lift)["figures"];
  EXPECT_EQ(figures["refine_iterations"], 40);
  EXPECT_GT(figures["refine_seconds"].get<double>(), 0);
  EXPECT_NE((*lift)["brief"].get<std::string>().find("refined over 40 iterations"), std::string::npos);
  const sdk::GaussianField seg = scene::ReadFieldPly(dir_ / "seg_refine" / "field.ply");
  test::ExpectSameGeometryAndColour(seg, field_);
  std::ifstream yaml(dir_ / "seg_refine" / "scene.yaml");
  const std::string text((std::istreambuf_iterator<char>(yaml)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("refine: true"), std::string::npos) << text;
  EXPECT_NE(text.find("refine_iterations: 40"), std::string::npos) << text;
  const nlohmann::json scores = Scores(dir_ / "seg_refine" / "field.ply");
  EXPECT_GT(scores.value("miou_m", 0.0), 50.0) << scores.dump();
  EXPECT_GT(scores.value("miou_3d", 0.0), 40.0) << scores.dump();
}

TEST_F(SegmentEndToEnd, PointmapsRenderedFromTheFieldServeAssociation) {
  const Outcome o = RunTool(Segment("--pointmap field", "seg_field_depth"));
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const auto summary = nlohmann::json::parse(o.out);
  EXPECT_EQ((*Stage(summary, "pointmap"))["plugin"], "org.ccgs.pointmap.field_depth");
  EXPECT_GT((*Stage(summary, "pointmap"))["figures"]["valid_points"].get<double>(), 0.9 * 14 * 128 * 96);
  const nlohmann::json scores = Scores(dir_ / "seg_field_depth" / "field.ply");
  EXPECT_GT(scores.value("miou_m", 0.0), 50.0) << scores.dump();
  EXPECT_GT(scores.value("miou_3d", 0.0), 40.0) << scores.dump();
}

TEST_F(SegmentEndToEnd, AFieldNoCameraSeesIsRefusedNamingTheFileAndWritesNothing) {
  sdk::GaussianField far = field_;
  for (std::size_t i = 0; i < far.size(); ++i) far.means[3 * i + 2] += 1000.f;
  const fs::path ply = dir_ / "far.ply";
  scene::WriteFieldPly(ply, far, {false, false});
  const std::string command = "segment --quiet " + ply.string() + " --dataset " + (dir_ / "scene").string() +
                              " --segmenter noisy_gt --segmenter-option gt_dir=" + (dir_ / "scene").string() +
                              " --pointmap field --out " + (dir_ / "seg_far").string();
  const Outcome o = RunTool(command);
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_NE(o.err.find(ply.string() + ": no camera of the 16 frames sees the field"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(dir_ / "seg_far"));
  // With the dataset's depth the lift stage itself refuses it.
  const Outcome depth = RunTool(
      "segment --quiet " + ply.string() + " --dataset " + (dir_ / "scene").string() +
          " --segmenter noisy_gt --segmenter-option gt_dir=" + (dir_ / "scene").string() + " --out " +
          (dir_ / "seg_far").string());
  EXPECT_EQ(depth.exit_code, 1);
  EXPECT_NE(depth.err.find(ply.string() + ": none of its"), std::string::npos) << depth.err;
  EXPECT_FALSE(fs::exists(dir_ / "seg_far"));
}

TEST_F(SegmentEndToEnd, UsageErrorsExitTwo) {
  EXPECT_EQ(RunTool("segment " + (dir_ / "splat.ply").string() + " --dataset scene --out x").exit_code, 2);
  const Outcome both = RunTool("segment " + (dir_ / "splat.ply").string() +
                                   " --dataset scene --masks m --segmenter rgbd --out x");
  EXPECT_EQ(both.exit_code, 2);
  const Outcome help = RunTool("segment --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("--masks"), std::string::npos);
  EXPECT_NE(help.out.find("Inria 3DGS output folder"), std::string::npos);
  EXPECT_NE(help.out.find("--refine"), std::string::npos);
  const Outcome no_iterations =
      RunTool("segment " + (dir_ / "splat.ply").string() + " --dataset scene --masks m --out x --refine-iterations 0");
  EXPECT_EQ(no_iterations.exit_code, 2);
  EXPECT_NE(no_iterations.err.find("--refine-iterations"), std::string::npos) << no_iterations.err;
}

TEST_F(SegmentEndToEnd, AnOutputFolderHoldingTheFieldIsRefused) {
  const fs::path inside = dir_ / "inside";
  fs::create_directories(inside);
  fs::copy_file(dir_ / "splat.ply", inside / "splat.ply", fs::copy_options::overwrite_existing);
  const Outcome o = RunTool("segment --quiet " + (inside / "splat.ply").string() + " --dataset " +
                                (dir_ / "scene").string() + " --segmenter noisy_gt --segmenter-option gt_dir=" +
                                (dir_ / "scene").string() + " --out " + inside.string());
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_NE(o.err.find("the field"), std::string::npos) << o.err;
  EXPECT_TRUE(fs::exists(inside / "splat.ply"));
}
