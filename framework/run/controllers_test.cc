// The demo and ablation controllers through the run library alone (as a host application calls
// them), with the build tree's plugins: what the caller's evaluation adds reaches the committed
// summary, and an ablation row keeps its figures and writes nothing of its own.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "framework/plugin/search_path.h"
#include "framework/run/ablation.h"
#include "framework/run/demo.h"

namespace ccgs::run {
namespace {
namespace fs = std::filesystem;

fs::path Scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("ccgs_controllers_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

DemoOptions SmallDemo(const fs::path& out) {
  DemoOptions options;
  options.out = out;
  options.scene.frames = 8;
  options.scene.width = 64;
  options.scene.height = 48;
  options.test_every = 4;
  options.iterations = 150;
  options.device = "cpu";
  return options;
}

TEST(RunDemo, TheCallersEvaluationIsAStepOfTheCommittedSummary) {
  const fs::path out = Scratch("demo");
  const auto host = plugin::LoadPlugins(plugin::DefaultSearchPath());
  std::set<std::string> steps_seen;
  const auto progress = [&](const sdk::ProgressEvent& event) {
    steps_seen.insert(event.step);
    return true;
  };
  int evaluated = 0;
  const auto evaluate = [&](RunState& state) {
    ++evaluated;
    EXPECT_TRUE(state.result.has_field);
    std::ofstream(state.staging() / "evaluation.txt") << "gaussians " << state.result.field.size() << "\n";
    return std::vector<pipeline::StageRecord>{
        {"evaluate", "", 0.5, {"scored", {{"gaussians", double(state.result.field.size())}}}}};
  };
  const DemoSummary demo = RunDemo(SmallDemo(out), *host, progress, evaluate);
  EXPECT_EQ(evaluated, 1);
  EXPECT_EQ(demo.config, out / "scene.yaml");
  EXPECT_TRUE(fs::is_regular_file(demo.config));
  EXPECT_TRUE(fs::is_directory(out / "scene"));
  const fs::path result = demo.run.output;
  EXPECT_EQ(fs::weakly_canonical(result), fs::weakly_canonical(out / "result"));
  for (const char* file : {"field.ply", "summary.json", "report.html", "evaluation.txt"})
    EXPECT_TRUE(fs::is_regular_file(result / file)) << file;
  EXPECT_GE(steps_seen.size(), 4u) << "progress saw " << steps_seen.size() << " steps";
  nlohmann::json summary;
  std::ifstream(result / "summary.json") >> summary;
  std::vector<std::string> stages;
  double gaussians = -1;
  for (const auto& stage : summary["stages"]) {
    stages.push_back(stage["stage"].get<std::string>());
    if (stage["stage"] == "evaluate") gaussians = stage["figures"]["gaussians"].get<double>();
  }
  ASSERT_GE(stages.size(), 6u);
  EXPECT_EQ(stages.front(), "generate");
  EXPECT_GT(gaussians, 100);
  EXPECT_EQ(demo.run.json["stages"].size(), summary["stages"].size());
  fs::remove_all(out);
}

TEST(RunAblation, RowsKeepTheScorersFiguresAndWriteOnlyTheReport) {
  const fs::path out = Scratch("ablation");
  const auto host = plugin::LoadPlugins(plugin::DefaultSearchPath());
  DemoOptions demo = SmallDemo(out);
  RunDemo(demo, *host, {});  // a room with ground truth and its config
  const fs::path before = out / "result";
  const auto files_before = fs::file_size(before / "field.ply");

  AblationOptions options;
  options.config = out / "scene.yaml";
  options.presets = {pipeline::Preset::kCcgs};
  options.iterations = 60;
  int scored = 0;
  const auto score = [&](const sdk::GaussianField& field, const io::Dataset& dataset) {
    ++scored;
    return sdk::Figures{{"gaussians", double(field.size())}, {"frames", double(dataset.size())}};
  };
  const AblationTable table = RunAblation(options, *host, {}, score);
  EXPECT_EQ(scored, 4);
  ASSERT_EQ(table.rows.size(), 4u);
  const char* names[] = {"ccgs_baseline", "ccgs_pointmap", "ccgs_plane", "ccgs_split"};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(table.rows[i]["row"], names[i]);
    EXPECT_GT(table.rows[i]["gaussians"].get<double>(), 100);
    EXPECT_EQ(table.rows[i]["frames"].get<double>(), 8);
    EXPECT_GT(table.rows[i]["seconds"].get<double>(), 0);
  }
  EXPECT_EQ(table.rows[0]["associator"], "org.ccgs.associator.video2d");
  EXPECT_TRUE(table.rows[3]["split_projection"].get<bool>());
  EXPECT_EQ(table.report, before / "ablate" / "report.html");
  EXPECT_TRUE(fs::is_regular_file(table.report));
  for (const char* name : names) EXPECT_FALSE(fs::exists(before / "ablate" / name)) << name;
  EXPECT_EQ(fs::file_size(before / "field.ply"), files_before);  // the run's own output is untouched
  // plane_knn outside [3, 64] is refused before any row runs.
  options.plane_knn = {2};
  scored = 0;
  EXPECT_THROW(RunAblation(options, *host, {}, score), InputError);
  EXPECT_EQ(scored, 0);
  fs::remove_all(out);
}

}  // namespace
}  // namespace ccgs::run
