// `ccgs export` and `ccgs edit` end to end through the tool: outputs, JSON figures, the edits'
// effect on the written field, before/after renders, and the user errors (unknown format, missing
// file, unknown object id) with messages that name the culprit.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "framework/io/image_io.h"
#include "framework/io/ply.h"
#include "framework/scene/field_ply.h"
#include "tests/exporters/export_test_util.h"

namespace ccgs::exporters {
namespace {
namespace fs = std::filesystem;
using testing::FreshDir;
using testing::RunCommand;

const std::string kTool = CCGS_TOOL;

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = FreshDir(std::string("cli_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    scene::RandomFieldOptions o;
    o.gaussians = 1200;
    o.objects = 3;
    field_ = scene::RandomField(o);
    scene::FieldMetadata meta;
    meta.class_names = {{2, "sofa"}};
    scene::WriteFieldPly(dir_ / "field.ply", field_, {}, &meta);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::size_t Count(sdk::label_t id) const { return std::count(field_.labels.begin(), field_.labels.end(), id); }
  fs::path dir_;
  sdk::GaussianField field_;
};

TEST_F(CliTest, ExportWritesEveryFormatAndReportsJson) {
  const auto r = RunCommand(kTool + " export " + (dir_ / "field.ply").string() + " --out " + (dir_ / "out").string() +
                            " --format glb,ply,pcd,cloud --per-object --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto doc = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  EXPECT_EQ(doc["gaussians"], field_.size());
  EXPECT_EQ(doc["objects"], 3);
  EXPECT_EQ(doc["files"].size(), 4u * 4u);
  for (const auto& f : doc["files"]) EXPECT_TRUE(fs::exists(f["path"].get<std::string>())) << f;
  std::ifstream in(dir_ / "out" / "objects.json");
  const auto objects = nlohmann::json::parse(in);
  EXPECT_EQ(objects["objects"][1]["class"], "sofa");
  EXPECT_EQ(objects["objects"][1]["name"], "sofa_2");
  EXPECT_EQ(objects["objects"][1]["gaussians"], Count(2));
}

TEST_F(CliTest, ExportAcceptsALabelledPointCloud) {
  sdk::SegmentedPointCloud cloud;
  cloud.xyz = {0, 0, 1, 1, 0, 1, 0, 1, 1, 2, 2, 2};
  cloud.rgb = {10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110, 120};
  cloud.labels = {4, 4, 0, 7};
  io::WriteSegmentedPointCloudPly(dir_ / "cloud.ply", cloud);
  const auto r = RunCommand(kTool + " export " + (dir_ / "cloud.ply").string() + " -o " + (dir_ / "out").string() +
                            " -f ply --per-object --point-scale 0.05");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto seven = scene::ReadFieldPly(dir_ / "out" / "object_7.ply");
  ASSERT_EQ(seven.size(), 1u);
  EXPECT_NEAR(std::exp(seven.log_scales[0]), 0.05f, 1e-6);
  EXPECT_EQ(scene::ReadFieldPly(dir_ / "out" / "object_4.ply").size(), 2u);
}

TEST_F(CliTest, ExportErrorsNameTheCulprit) {
  auto r = RunCommand(kTool + " export " + (dir_ / "field.ply").string() + " --out " + (dir_ / "out").string() + " --format stl2");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("unknown export format 'stl2'"), std::string::npos) << r.output;
  r = RunCommand(kTool + " export " + (dir_ / "missing.ply").string() + " --out " + (dir_ / "out").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("missing.ply"), std::string::npos) << r.output;
  sdk::GaussianField empty;
  scene::WriteFieldPly(dir_ / "empty.ply", empty);
  r = RunCommand(kTool + " export " + (dir_ / "empty.ply").string() + " --out " + (dir_ / "out").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("empty"), std::string::npos) << r.output;
}

TEST_F(CliTest, EditRemovesMovesAndRenders) {
  const auto r = RunCommand(kTool + " edit " + (dir_ / "field.ply").string() + " --remove 2 --move 1:0.5,0,-1 --rotate 3:0,1,0,90" +
                            " --out " + (dir_ / "edited.ply").string() + " --render " + (dir_ / "renders").string() +
                            " --render-width 96 --render-height 72 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto doc = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  EXPECT_EQ(doc["gaussians_after"], field_.size() - Count(2));
  const sdk::GaussianField edited = scene::ReadFieldPly(dir_ / "edited.ply");
  ASSERT_EQ(edited.size(), field_.size() - Count(2));
  EXPECT_EQ(std::count(edited.labels.begin(), edited.labels.end(), 2), 0);
  std::size_t j = 0;
  for (std::size_t i = 0; i < field_.size(); ++i) {
    if (field_.labels[i] == 2) continue;
    if (field_.labels[i] == 1) {
      ASSERT_FLOAT_EQ(edited.means[j * 3], field_.means[i * 3] + 0.5f);
      ASSERT_FLOAT_EQ(edited.means[j * 3 + 2], field_.means[i * 3 + 2] - 1.0f);
    } else if (field_.labels[i] == 0) {
      ASSERT_EQ(edited.means[j * 3], field_.means[i * 3]);
    }
    ++j;
  }
  // The classifier travels through the sidecar.
  EXPECT_EQ(edited.class_labels, field_.class_labels);
  const auto before = io::ReadImageRgb8(dir_ / "renders" / "before.png");
  const auto after = io::ReadImageRgb8(dir_ / "renders" / "after.png");
  ASSERT_EQ(before.width, 96);
  ASSERT_EQ(after.height, 72);
  EXPECT_NE(before.pixels, after.pixels);
  EXPECT_GT(std::count_if(before.pixels.begin(), before.pixels.end(), [](std::uint8_t v) { return v > 0; }), 100);
}

TEST_F(CliTest, EditExtractAndUnknownId) {
  auto r = RunCommand(kTool + " edit " + (dir_ / "field.ply").string() + " --extract 3 --out " + (dir_ / "three.ply").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto three = scene::ReadFieldPly(dir_ / "three.ply");
  EXPECT_EQ(three.size(), Count(3));
  r = RunCommand(kTool + " edit " + (dir_ / "field.ply").string() + " --remove 99 --out " + (dir_ / "x.ply").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("object id 99 is not in the scene"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "x.ply"));
  r = RunCommand(kTool + " edit " + (dir_ / "field.ply").string() + " --move 1:1,2 --out " + (dir_ / "x.ply").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--move '1:1,2'"), std::string::npos) << r.output;
}

// Names and the up axis go from `ccgs edit` through the sidecar into every export; merge moves
// one object's Gaussians into another; a bad --rename or --up is a usage error naming it.
TEST_F(CliTest, EditNamesAndMergesAndExportCarriesNamesAndUp) {
  auto r = RunCommand(kTool + " edit " + (dir_ / "field.ply").string() + " --merge 1,3 --rename 2:green\\ sofa" +
                      " --out " + (dir_ / "named.ply").string() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto doc = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  ASSERT_EQ(doc["edits"].size(), 2u) << doc.dump();
  EXPECT_EQ(doc["edits"][0]["edit"], "merge");
  EXPECT_EQ(doc["edits"][0]["gaussians"], Count(3));
  EXPECT_EQ(doc["edits"][1]["name"], "green sofa");
  scene::FieldMetadata meta;
  const sdk::GaussianField named = scene::ReadFieldPly(dir_ / "named.ply", &meta);
  EXPECT_EQ(std::count(named.labels.begin(), named.labels.end(), 3), 0);
  EXPECT_EQ(meta.object_names.at(2), "green sofa");
  EXPECT_EQ(meta.class_names.at(2), "sofa");

  r = RunCommand(kTool + " export " + (dir_ / "named.ply").string() + " --out " + (dir_ / "out").string() +
                 " --format glb --up +z --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(dir_ / "out" / "objects.json");
  const auto objects = nlohmann::json::parse(in);
  EXPECT_EQ(objects["scene"]["up"]["axis"], "+z");
  EXPECT_EQ(objects["scene"]["up"]["source"], "option");
  bool found = false;
  for (const auto& o : objects["objects"]) found = found || (o["id"] == 2 && o["name"] == "green sofa");
  EXPECT_TRUE(found) << objects.dump();
  std::ifstream glb(dir_ / "out" / "scene.glb", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(glb)), std::istreambuf_iterator<char>());
  EXPECT_NE(bytes.find("green sofa"), std::string::npos);  // the node and the name table
  EXPECT_NE(bytes.find("the field's up axis +z turned to +Y"), std::string::npos);

  r = RunCommand(kTool + " export " + (dir_ / "named.ply").string() + " --out " + (dir_ / "out2").string() + " --up +w");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--up: '+w' is not an axis"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "out2"));
  r = RunCommand(kTool + " edit " + (dir_ / "field.ply").string() + " --rename 2: --out " + (dir_ / "x.ply").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--rename '2:'"), std::string::npos) << r.output;
  r = RunCommand(kTool + " edit " + (dir_ / "field.ply").string() + " --merge 1,1 --out " + (dir_ / "x.ply").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("cannot be merged with itself"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "x.ply"));
}

}  // namespace
}  // namespace ccgs::exporters
