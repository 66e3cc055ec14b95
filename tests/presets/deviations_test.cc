// The presets and their documentation: docs/DEVIATIONS.md's table is the code's preset table, the
// `ccgs` column is each plugin's own default, the `paper` column is accepted by the plugin, and a
// scene config's `preset:` fills only what the config leaves unset.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <tuple>

#include "ccgs/sdk/options.h"
#include "framework/core/check.h"
#include "framework/pipeline/presets.h"
#include "framework/pipeline/scene_config.h"
#include "plugins/association/pointmap_association.h"
#include "plugins/optimizer_ccgs/optimizer_options.h"

namespace ccgs::pipeline {
namespace {

using Row = std::tuple<std::string, std::string, std::string, std::string>;  // plugin, key, paper, ccgs

std::string Unquote(std::string cell) {
  const auto first = cell.find_first_not_of(' '), last = cell.find_last_not_of(' ');
  cell = first == std::string::npos ? "" : cell.substr(first, last - first + 1);
  if (cell.size() >= 2 && cell.front() == '`' && cell.back() == '`') cell = cell.substr(1, cell.size() - 2);
  return cell;
}

// The rows of the deviations table: lines "| `plugin` | `key` | `paper` | `ccgs` | why |".
std::set<Row> DocumentedRows() {
  std::ifstream in(std::string(CCGS_SOURCE_DIR) + "/docs/DEVIATIONS.md");
  EXPECT_TRUE(in) << "docs/DEVIATIONS.md is missing";
  std::set<Row> rows;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("| `", 0) != 0) continue;
    std::vector<std::string> cells;
    std::stringstream split(line.substr(1));
    for (std::string cell; std::getline(split, cell, '|');) cells.push_back(Unquote(cell));
    EXPECT_GE(cells.size(), 5u) << line;
    if (cells.size() < 5) continue;
    EXPECT_FALSE(cells[4].empty()) << "a deviation without its reason: " << line;
    rows.insert({cells[0], cells[1], cells[2], cells[3]});
  }
  return rows;
}

TEST(Deviations, TheDocumentedTableIsThePresetTable) {
  std::set<Row> code;
  for (const PresetOption& o : PresetTable()) code.insert({o.plugin, o.key, o.paper, o.ccgs});
  const std::set<Row> documented = DocumentedRows();
  for (const Row& r : code) EXPECT_TRUE(documented.count(r)) << "not in docs/DEVIATIONS.md: " << std::get<1>(r);
  for (const Row& r : documented) EXPECT_TRUE(code.count(r)) << "documented but not a preset option: " << std::get<1>(r);
  EXPECT_EQ(code.size(), PresetTable().size()) << "an option is listed twice";
}

// Each plugin's options as text, read from a key/value map exactly as the plugin reads them.
using Reader = std::function<std::map<std::string, std::string>(const std::map<std::string, std::string>&)>;

std::string Number(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

std::vector<std::pair<std::string, std::string>> Pairs(const std::map<std::string, std::string>& values) {
  return {values.begin(), values.end()};
}

std::map<std::string, std::string> AssociationFields(const std::map<std::string, std::string>& values) {
  const association::PointmapAssociationOptions a = association::PointmapAssociationSchema().Parse(Pairs(values));
  return {{"mode", a.mode == association::AssociationMode::kAdjacent ? "adjacent" : "accumulated"},
          {"merge_min_frames", Number(a.merge_min_frames)}};
}

std::map<std::string, std::string> OptimizerFields(const std::map<std::string, std::string>& values) {
  const optim::OptimizerOptions r = optim::OptimizerSchema().Parse(Pairs(values));
  r.Check();
  return {{"iterations", Number(r.iterations)},
          {"lr_sh_dc", Number(r.lr_sh_dc)},
          {"lr_sh_rest", Number(r.lr_sh_rest)},
          {"lr_scaling", Number(r.lr_scaling)},
          {"max_gaussians", Number(static_cast<double>(r.max_gaussians))},
          {"max_growth", Number(r.max_growth)},
          {"max_initial_gaussians", Number(static_cast<double>(r.max_initial_gaussians))}};
}

const std::map<std::string, Reader>& Readers() {
  static const std::map<std::string, Reader> readers = {{"org.ccgs.associator.pointmap", AssociationFields},
                                                        {"org.ccgs.optimizer.ccgs", OptimizerFields}};
  return readers;
}

TEST(Deviations, TheCcgsColumnIsEachPluginsDefaultAndThePaperColumnIsAccepted) {
  for (const PresetOption& o : PresetTable()) {
    ASSERT_TRUE(Readers().count(o.plugin)) << o.plugin;
    const Reader& read = Readers().at(o.plugin);
    const auto defaults = read({});
    ASSERT_TRUE(defaults.count(o.key)) << o.key << " is not read by the test";
    EXPECT_EQ(read({{o.key, o.ccgs}}).at(o.key), defaults.at(o.key)) << o.plugin << " " << o.key << ": the ccgs "
                                                                      << "value " << o.ccgs << " is not the default";
    EXPECT_NE(read({{o.key, o.paper}}).at(o.key), defaults.at(o.key)) << o.key << ": not a deviation";
  }
}

TEST(Deviations, ThePaperPresetIsAValidOptimiserConfigurationWithThe3dgsSchedule) {
  std::map<std::string, std::string> values;
  for (const PresetOption& p : PresetTable()) {
    if (p.plugin == "org.ccgs.optimizer.ccgs") values[p.key] = p.paper;
  }
  const optim::OptimizerOptions r = optim::OptimizerSchema().Parse(Pairs(values));
  r.Check();
  EXPECT_EQ(r.iterations, 30000);
  EXPECT_EQ(r.DensifyFrom(), 500);
  EXPECT_EQ(r.DensifyUntil(), 15000);
  EXPECT_EQ(r.DensificationInterval(), 100);
  EXPECT_EQ(r.OpacityResetInterval(), 3000);
  EXPECT_EQ(r.PlaneRefitInterval(), 1000);
  EXPECT_DOUBLE_EQ(r.lr_sh_dc, 2.5e-3);
}

SceneConfig Parse(const std::string& text) { return ParseSceneConfig(text, "scene.yaml", "/data"); }

const char* kStages =
    "dataset: room\noutput: out\n"
    "segmenter: {plugin: org.ccgs.segmenter.rgbd}\n"
    "pointmap: {plugin: org.ccgs.pointmap.depth}\n"
    "associator: {plugin: org.ccgs.associator.pointmap}\n"
    "optimizer: {plugin: org.ccgs.optimizer.ccgs, options: {iterations: 40}}\n";

TEST(Presets, FillWhatTheConfigLeavesUnsetAndNothingElse) {
  const SceneConfig ccgs = Parse(kStages);
  EXPECT_EQ(ccgs.preset, Preset::kCcgs);
  EXPECT_EQ(ccgs.associator->options.at("mode"), "accumulated");
  EXPECT_EQ(ccgs.optimizer->options.at("iterations"), "40");  // the config's own value wins
  EXPECT_EQ(ccgs.optimizer->options.at("lr_sh_dc"), "2e-2");
  EXPECT_TRUE(ccgs.segmenter->options.empty());  // a plugin the table does not name is left alone

  const SceneConfig paper = Parse(std::string("preset: paper\n") + kStages);
  EXPECT_EQ(paper.preset, Preset::kPaper);
  EXPECT_EQ(paper.associator->options.at("mode"), "adjacent");
  EXPECT_EQ(paper.associator->options.at("merge_min_frames"), "0");
  EXPECT_EQ(paper.optimizer->options.at("iterations"), "40");
  EXPECT_EQ(paper.optimizer->options.at("lr_sh_dc"), "2.5e-3");
  EXPECT_EQ(paper.optimizer->options.at("max_initial_gaussians"), "1000000000");
  EXPECT_STREQ(PresetName(paper.preset), "paper");
}

TEST(Presets, AnUnknownPresetNamesTheFileLineAndTheChoices) {
  try {
    Parse(std::string("preset: fast\n") + kStages);
    FAIL() << "an unknown preset was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scene.yaml:1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("expected 'paper' (the CCGS paper as written) or 'ccgs' (this project's "
                                         "method), got 'fast'"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace ccgs::pipeline
