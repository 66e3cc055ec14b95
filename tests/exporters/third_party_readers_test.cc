// The exports read by third-party tools from the npm registry, installed by
// scripts/install_export_readers into .deps/node (the tests skip, saying so, when they are absent):
//   @gltf-transform/cli: `inspect` lists every object's POINTS primitive with the splat attributes
//     and _LABEL; `validate` (the Khronos validator) reports nothing but the attribute names of
//     KHR_gaussian_splatting, which it does not know yet (a truncated file shows it does report).
//   @playcanvas/splat-transform: reads the 3DGS PLY, keeps the int label column through a
//     conversion to CSV, and filters by label to exactly one object's Gaussians.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>

#include "exporters/registry/registry.h"
#include "framework/io/ply.h"
#include "tests/exporters/export_test_util.h"

namespace ccgs::exporters {
namespace {
namespace fs = std::filesystem;
using testing::FreshDir;
using testing::RunCommand;
using testing::TestScene;

const fs::path kBin = fs::path(CCGS_SOURCE_DIR) / ".deps" / "node" / "node_modules" / ".bin";

std::string Tool(const char* name) {
  const fs::path tool = kBin / name;
  return fs::exists(tool) ? tool.string() : std::string();
}

#define REQUIRE_TOOL(var, name)                                                                   \
  const std::string var = Tool(name);                                                             \
  if (var.empty()) GTEST_SKIP() << name << " is not installed in " << kBin.string()                \
                                << " (run scripts/install_export_readers)"

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

class ThirdPartyReaders : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = FreshDir("third_party");
    scene_ = std::make_unique<scene::SceneGraph>(TestScene(1500));
    ExportOptions options;
    options.out_dir = dir_;
    options.per_object = true;
    ExportScene(*scene_, {"ply", "glb"}, options);
  }
  static void TearDownTestSuite() {
    fs::remove_all(dir_);
    scene_.reset();
  }
  static fs::path dir_;
  static std::unique_ptr<scene::SceneGraph> scene_;
};
fs::path ThirdPartyReaders::dir_;
std::unique_ptr<scene::SceneGraph> ThirdPartyReaders::scene_;

TEST_F(ThirdPartyReaders, GltfTransformInspectListsEveryObjectWithSplatAttributes) {
  REQUIRE_TOOL(gltf_transform, "gltf-transform");
  const auto r = RunCommand(gltf_transform + " inspect " + (dir_ / "scene.glb").string() + " --format csv");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::map<std::string, std::string> rows;  // mesh name -> its CSV row
  for (const std::string& line : Lines(r.output)) {
    if (line.find(",POINTS,") != std::string::npos) rows[line.substr(line.find(',') + 1, line.find(",POINTS,") - line.find(',') - 1)] = line;
  }
  ASSERT_EQ(rows.size(), scene_->objects().size() + 1) << r.output;
  for (const auto& object : scene_->objects()) {
    ASSERT_TRUE(rows.count(object.name)) << object.name << "\n" << r.output;
    const std::string& row = rows[object.name];
    // name,mode,meshPrimitives,glPrimitives,vertices,...
    EXPECT_NE(row.find(",POINTS,1," + std::to_string(object.count()) + "," + std::to_string(object.count()) + ","),
              std::string::npos) << row;
    for (const char* attribute : {"POSITION:f32", "COLOR_0:u8_norm", "_LABEL:f32", "KHR_gaussian_splatting:ROTATION:f32",
                                  "KHR_gaussian_splatting:SCALE:f32", "KHR_gaussian_splatting:OPACITY:f32",
                                  "KHR_gaussian_splatting:SH_DEGREE_0_COEF_0:f32", "KHR_gaussian_splatting:SH_DEGREE_3_COEF_6:f32"}) {
      EXPECT_NE(row.find(attribute), std::string::npos) << attribute << " missing in " << row;
    }
  }
  EXPECT_NE(r.output.find("KHR_gaussian_splatting"), std::string::npos);
}

TEST_F(ThirdPartyReaders, KhronosValidatorFindsNothingButTheNewAttributeNames) {
  REQUIRE_TOOL(gltf_transform, "gltf-transform");
  for (const char* file : {"scene.glb", "object_2.glb"}) {
    const auto r = RunCommand(gltf_transform + " validate " + (dir_ / file).string() + " --format csv");
    int errors = 0;
    for (const std::string& line : Lines(r.output)) {
      // code,message,severity,pointer; severity 0 = error
      if (line.find(",0,/") == std::string::npos && line.find(",0,") == std::string::npos) continue;
      if (line.rfind("code,", 0) == 0) continue;
      ++errors;
      EXPECT_EQ(line.rfind("MESH_PRIMITIVE_INVALID_ATTRIBUTE,", 0), 0u) << file << ": a real validation error: " << line;
      EXPECT_NE(line.find("/attributes/KHR_gaussian_splatting:"), std::string::npos) << file << ": " << line;
    }
    // The validator knows POSITION, COLOR_0 and _LABEL; it flags only the extension's names.
    const int per_mesh = 3 + 16;  // ROTATION, SCALE, OPACITY + 16 SH coefficients
    const int meshes = std::string(file) == "scene.glb" ? static_cast<int>(scene_->objects().size()) + 1 : 1;
    EXPECT_TRUE(errors == 0 || errors == per_mesh * meshes) << file << ": " << errors << " errors\n" << r.output;
  }
  // And it does report a broken file.
  {
    std::ifstream in(dir_ / "scene.glb", std::ios::binary);
    std::string bytes(4000, '\0');
    in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    std::ofstream(dir_ / "broken.glb", std::ios::binary) << bytes;
  }
  const auto broken = RunCommand(gltf_transform + " validate " + (dir_ / "broken.glb").string() + " --format csv");
  EXPECT_NE(broken.output.find("GLB_UNEXPECTED_END_OF_CHUNK_DATA"), std::string::npos) << broken.output;
}

TEST_F(ThirdPartyReaders, SplatTransformKeepsTheLabelColumn) {
  REQUIRE_TOOL(splat_transform, "splat-transform");
  const fs::path csv = dir_ / "converted.csv";
  const auto r = RunCommand(splat_transform + " -w " + (dir_ / "scene.ply").string() + " " + csv.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto lines = Lines([&] {
    std::ifstream in(csv);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }());
  ASSERT_EQ(lines.size(), scene_->field().size() + 1);
  std::vector<std::string> header;
  {
    std::stringstream in(lines[0]);
    for (std::string h; std::getline(in, h, ',');) header.push_back(h);
  }
  const auto label_column = std::find(header.begin(), header.end(), "label") - header.begin();
  ASSERT_LT(label_column, static_cast<long>(header.size())) << "label column lost: " << lines[0];
  std::map<int, std::size_t> counts;
  for (std::size_t row = 1; row < lines.size(); ++row) {
    std::stringstream in(lines[row]);
    std::string value;
    for (long c = 0; c <= label_column; ++c) std::getline(in, value, ',');
    ++counts[std::stoi(value)];
  }
  for (const auto& object : scene_->objects()) EXPECT_EQ(counts[object.id], object.count()) << "object " << object.id;
  EXPECT_EQ(counts[0], scene_->unlabelled().count());
}

TEST_F(ThirdPartyReaders, SplatTransformFiltersOneObjectByLabel) {
  REQUIRE_TOOL(splat_transform, "splat-transform");
  const fs::path out = dir_ / "only_2.ply";
  const auto r = RunCommand(splat_transform + " -w " + (dir_ / "scene.ply").string() + " -V label,eq,2 " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const io::PlyData ply = io::ReadPly(out);
  const auto labels = ply.Element("vertex").GetInt("label");
  EXPECT_EQ(labels.size(), scene_->Object(2).count());
  EXPECT_EQ(std::count(labels.begin(), labels.end(), 2), static_cast<long>(labels.size()));
  // Its per-object file reads too.
  const auto r2 = RunCommand(splat_transform + " -w " + (dir_ / "object_3.ply").string() + " " + (dir_ / "o3.ply").string());
  ASSERT_EQ(r2.exit_code, 0) << r2.output;
  EXPECT_EQ(io::ReadPly(dir_ / "o3.ply").Element("vertex").GetInt("label"),
            std::vector<std::int32_t>(scene_->Object(3).count(), 3));
}

}  // namespace
}  // namespace ccgs::exporters
