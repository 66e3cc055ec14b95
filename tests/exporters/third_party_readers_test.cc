// The exports read by the tools their users have. From the npm registry, installed by
// scripts/install_export_readers into .deps/node, and from Debian (scripts/bootstrap); each test
// skips, saying so, when its reader is absent:
//   @gltf-transform/cli: `inspect` lists every object's POINTS primitive with the splat attributes
//     and _FEATURE_ID_0; `validate` (the Khronos validator) reports nothing on splat GLBs but the
//     attribute names of KHR_gaussian_splatting, which it does not know yet, and no error or
//     warning on mesh glTF (a truncated file shows it does report).
//   @playcanvas/splat-transform: reads the 3DGS PLY keeping the label column (and filters by it),
//     reads ccgs's SPZ (through Niantic's decoder) and SOG with every Gaussian, each object's
//     Gaussians where objects.json says they are.
//   Spark (@sparkjsdev/spark): its decoder reads the SPZ and SOG with every Gaussian.
//   three.js: PCDLoader reads the PCD's colour and labels; GLTFLoader the mesh and splat GLBs
//     with linear colours and the _FEATURE_ID_0 ids. loaders.gl reads the PCD's points.
//   CloudCompare (Debian, headless): keeps the labelled point cloud's and mesh's ids as a scalar
//     field. Blender (Debian, headless): imports the scene mesh GLB, an object per id, and places
//     one object's splat PLY, splat GLB, mesh GLB and mesh OBJ of a z-up field in one world box.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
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

const fs::path kModules = fs::path(CCGS_SOURCE_DIR) / ".deps" / "node" / "node_modules";
const fs::path kReaders = fs::path(CCGS_SOURCE_DIR) / "tests" / "exporters" / "readers";

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string Tool(const char* name) {
  const fs::path tool = kBin / name;
  return fs::exists(tool) ? tool.string() : std::string();
}

#define REQUIRE_TOOL(var, name)                                                                   \
  const std::string var = Tool(name);                                                             \
  if (var.empty()) GTEST_SKIP() << name << " is not installed in " << kBin.string()                \
                                << " (run scripts/install_export_readers)"

#define REQUIRE_MODULE(name)                                                                       \
  if (!fs::exists(kModules / name / "package.json"))                                               \
  GTEST_SKIP() << name << " is not installed in " << kModules.string() << " (run scripts/install_export_readers)"

// A program from Debian (scripts/bootstrap installs it), or empty.
std::string Program(const char* name) {
  const auto r = RunCommand(std::string("command -v ") + name);
  return r.exit_code == 0 ? Lines(r.output).at(0) : std::string();
}

#define REQUIRE_PROGRAM(var, name) \
  const std::string var = Program(name); \
  if (var.empty()) GTEST_SKIP() << name << " is not installed (scripts/bootstrap installs it from Debian)"

// Runs one of tests/exporters/readers/*.mjs on a file and parses the JSON it prints.
nlohmann::json RunReader(const char* script, const fs::path& file) {
  const auto r = RunCommand("node " + (kReaders / script).string() + " " + kModules.string() + " " + file.string());
  EXPECT_EQ(r.exit_code, 0) << script << " on " << file << ":\n" << r.output;
  const auto lines = Lines(r.output);
  EXPECT_FALSE(lines.empty()) << r.output;
  return lines.empty() ? nlohmann::json() : nlohmann::json::parse(lines.back());
}

// A CSV file as a header and rows of numbers.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::size_t Column(const std::string& name) const {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  }
};

Csv ReadCsv(const fs::path& path) {
  Csv csv;
  std::ifstream in(path);
  std::string line;
  if (std::getline(in, line)) {
    std::stringstream cells(line);
    for (std::string h; std::getline(cells, h, ',');) csv.header.push_back(h);
  }
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream cells(line);
    for (std::string v; std::getline(cells, v, ',');) row.push_back(std::stod(v));
    csv.rows.push_back(std::move(row));
  }
  return csv;
}

class ThirdPartyReaders : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = FreshDir("third_party");
    scene_ = std::make_unique<scene::SceneGraph>(TestScene(1500));
    ExportOptions options;
    options.out_dir = dir_;
    options.per_object = true;
    ExportScene(*scene_, {"ply", "glb", "spz", "sog", "pcd", "cloud"}, options);
    std::ifstream in(dir_ / "objects.json");
    objects_ = std::make_unique<nlohmann::json>(nlohmann::json::parse(in));
  }
  static void TearDownTestSuite() {
    fs::remove_all(dir_);
    scene_.reset();
    objects_.reset();
  }
  // splat-transform reads `file` (spz, sog); every Gaussian is there, in the field's axes, and
  // each object's Gaussians lie where objects.json's ranges say, within `tolerance`.
  void CheckGroupedByObject(const std::string& file, double tolerance) {
    REQUIRE_TOOL(splat_transform, "splat-transform");
    const fs::path csv_path = dir_ / (file + ".csv");
    const auto r = RunCommand(splat_transform + " -w " + (dir_ / file).string() + " " + csv_path.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const Csv csv = ReadCsv(csv_path);
    ASSERT_EQ(csv.rows.size(), scene_->field().size()) << file;
    const std::size_t x = csv.Column("x");
    ASSERT_LT(x + 2, csv.header.size());
    const auto& f = scene_->field();
    std::size_t checked = 0;
    for (const auto& object : (*objects_)["objects"]) {
      const auto ranges = object["ranges"];
      const auto range = std::find_if(ranges.begin(), ranges.end(), [&](const auto& e) { return e["path"] == file; });
      ASSERT_NE(range, ranges.end()) << file << " has no range for object " << object["id"];
      const auto& node = scene_->Object(object["id"].get<sdk::label_t>());
      ASSERT_EQ((*range)["count"].get<std::size_t>(), node.count());
      for (std::size_t j = 0; j < node.count(); ++j, ++checked) {
        const auto& row = csv.rows[(*range)["first"].get<std::size_t>() + j];
        for (int a = 0; a < 3; ++a) {
          ASSERT_NEAR(row[x + a], f.means[node.gaussians[j] * 3 + a], tolerance) << file << " object " << node.id << " Gaussian " << j;
        }
      }
    }
    EXPECT_EQ(checked + scene_->unlabelled().count(), f.size());
  }
  static fs::path dir_;
  static std::unique_ptr<scene::SceneGraph> scene_;
  static std::unique_ptr<nlohmann::json> objects_;
};
fs::path ThirdPartyReaders::dir_;
std::unique_ptr<scene::SceneGraph> ThirdPartyReaders::scene_;
std::unique_ptr<nlohmann::json> ThirdPartyReaders::objects_;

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
    for (const char* attribute : {"POSITION:f32", "COLOR_0:f32", "_FEATURE_ID_0:f32", "KHR_gaussian_splatting:ROTATION:f32",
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
    // The validator knows POSITION, COLOR_0 and _FEATURE_ID_0; it flags only the extension's names.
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

TEST_F(ThirdPartyReaders, SplatTransformReadsSpzWithEveryObjectInItsRange) {
  // 12 fractional bits: positions within half of 1/4096.
  CheckGroupedByObject("scene.spz", 0.5 / 4096 + 1e-6);
}

TEST_F(ThirdPartyReaders, SplatTransformReadsSogWithEveryObjectInItsRange) {
  // 16 bits over the log-transformed extent of the scene.
  CheckGroupedByObject("scene.sog", 2e-3);
}

TEST_F(ThirdPartyReaders, SplatTransformReadsPerObjectSpzAndSog) {
  REQUIRE_TOOL(splat_transform, "splat-transform");
  for (const char* file : {"object_2.spz", "object_2.sog"}) {
    const fs::path csv = dir_ / (std::string(file) + ".csv");
    const auto r = RunCommand(splat_transform + " -w " + (dir_ / file).string() + " " + csv.string());
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_EQ(ReadCsv(csv).rows.size(), scene_->Object(2).count()) << file;
  }
}

// Spark keeps the coordinates a file stores: SPZ's RUB frame, SOG's field axes.
TEST_F(ThirdPartyReaders, SparkReadsSpzAndSogWithEveryGaussian) {
  REQUIRE_MODULE("@sparkjsdev/spark");
  const auto& f = scene_->field();
  const std::size_t first = scene_->objects()[0].gaussians[0];  // the scene files start with object 1
  const struct {
    const char* file;
    const char* type;
    float sign;  // of y and z
  } cases[] = {{"scene.spz", "spz", -1.0f}, {"scene.sog", "pcsogszip", 1.0f}};
  for (const auto& c : cases) {
    const nlohmann::json read = RunReader("read_spark.mjs", dir_ / c.file);
    EXPECT_EQ(read["type"], c.type) << c.file;
    ASSERT_EQ(read["count"], f.size()) << c.file;
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(read["first_position"][a].get<double>(), (a == 0 ? 1.0f : c.sign) * f.means[first * 3 + a], 2e-3) << c.file;
    }
  }
  const nlohmann::json one = RunReader("read_spark.mjs", dir_ / "object_3.spz");
  EXPECT_EQ(one["count"], scene_->Object(3).count());
}

TEST_F(ThirdPartyReaders, ThreeAndLoadersGlReadThePcdColourAndLabels) {
  REQUIRE_MODULE("three");
  REQUIRE_MODULE("@loaders.gl/pcd");
  const auto& f = scene_->field();
  for (const char* file : {"scene.pcd", "object_3.pcd"}) {
    const nlohmann::json read = RunReader("read_pcd.mjs", dir_ / file);
    const auto& node = std::string(file) == "scene.pcd" ? scene_->unlabelled() : scene_->Object(3);
    const std::size_t first = std::string(file) == "scene.pcd" ? 0 : node.gaussians[0];
    const std::size_t count = std::string(file) == "scene.pcd" ? f.size() : node.count();
    ASSERT_EQ(read["three"]["count"], count) << file;
    ASSERT_TRUE(read["three"]["colours"].get<bool>()) << file << ": three.js found no colour";
    // three.js decodes the 8-bit sRGB colour to linear.
    const auto rgb = DcToRgb8(&f.sh[first * 48]);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(read["three"]["first_colour"][c].get<double>(), SrgbToLinear(rgb[c] / 255.0f), 1e-5) << file;
    }
    ASSERT_EQ(read["three"]["labels"].size(), count);
    EXPECT_EQ(read["three"]["labels"][0], f.labels[first]) << file;
    EXPECT_EQ(read["three"]["labels"][count - 1], std::string(file) == "scene.pcd" ? f.labels.back() : 3u);
    EXPECT_EQ(read["loaders_gl"]["count"], count) << file;
    for (int a = 0; a < 3; ++a) EXPECT_EQ(read["loaders_gl"]["first_position"][a].get<float>(), f.means[first * 3 + a]) << file;
    // loaders.gl 4.4.2 reads the rgb bytes, then overwrites COLOR_0 with the label field of any
    // labelled PCD (its parse-pcd.js; PCL's PointXYZRGBL files too): COLOR_0 holds either the
    // colour or, with that bug, the labels; anything else is a misread.
    ASSERT_TRUE(read["loaders_gl"]["colours"].get<bool>()) << file;
    const auto& values = read["loaders_gl"]["colour_values"];
    const bool colour = values[0] == rgb[0] && values[1] == rgb[1] && values[2] == rgb[2];
    bool labels = true;
    for (int k = 0; k < 3; ++k) labels = labels && values[k] == (f.labels[first + (std::string(file) == "scene.pcd" ? k : 0)] & 0xff);
    EXPECT_TRUE(colour || labels) << file << ": loaders.gl COLOR_0 " << values.dump();
  }
}

TEST_F(ThirdPartyReaders, ThreeGltfLoaderReadsLinearColourAndIdsOfSplatGlb) {
  REQUIRE_MODULE("three");
  const nlohmann::json read = RunReader("read_gltf.mjs", dir_ / "object_1.glb");
  ASSERT_EQ(read["meshes"].size(), 1u);
  const auto& mesh = read["meshes"][0];
  EXPECT_TRUE(mesh["points"].get<bool>());
  EXPECT_EQ(mesh["vertices"], scene_->Object(1).count());
  EXPECT_EQ(mesh["first_id"], 1);
  EXPECT_EQ(mesh["extras"]["id"], 1);
  const float* dc = &scene_->field().sh[scene_->Object(1).gaussians[0] * 48];
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(mesh["first_colour"][c].get<double>(), SrgbToLinear(DcToSrgb(dc[c])), 1e-5);
}

TEST_F(ThirdPartyReaders, CloudCompareKeepsTheLabelAsAScalarField) {
  REQUIRE_PROGRAM(cloudcompare, "CloudCompare");
  const fs::path asc = dir_ / "cc_object_2.asc";
  const auto r = RunCommand("QT_QPA_PLATFORM=offscreen timeout 120 " + cloudcompare + " -SILENT -AUTO_SAVE OFF -O " +
                            (dir_ / "object_2_points.ply").string() + " -C_EXPORT_FMT ASC -ADD_HEADER -SAVE_CLOUDS FILE " +
                            asc.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(asc);
  std::string header;
  std::getline(in, header);
  // "//X Y Z R G B label": the scalar field CloudCompare made of scalar_label.
  ASSERT_NE(header.find(" label"), std::string::npos) << header;
  std::size_t rows = 0;
  for (std::string line; std::getline(in, line); ++rows) {
    std::stringstream cells(line);
    std::vector<double> v;
    for (double x; cells >> x;) v.push_back(x);
    ASSERT_EQ(v.size(), 7u) << line;
    ASSERT_EQ(v[6], 2.0) << line;
  }
  EXPECT_EQ(rows, scene_->Object(2).count());
}

// Meshes of the sphere scene, in the formats editors open.
class ThirdPartyMeshReaders : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = FreshDir("third_party_mesh");
    scene_ = std::make_unique<scene::SceneGraph>(testing::SphereScene(1500));
    for (const char* extension : {"glb", "gltf", "ply"}) {
      ExportOptions options;
      options.out_dir = dir_ / extension;
      options.mesh.extension = extension;
      options.mesh.poisson_depth = 6;
      ExportScene(*scene_, {"mesh"}, options);
    }
  }
  static void TearDownTestSuite() {
    fs::remove_all(dir_);
    scene_.reset();
  }
  static fs::path dir_;
  static std::unique_ptr<scene::SceneGraph> scene_;
};
fs::path ThirdPartyMeshReaders::dir_;
std::unique_ptr<scene::SceneGraph> ThirdPartyMeshReaders::scene_;

TEST_F(ThirdPartyMeshReaders, KhronosValidatorFindsNoErrorOrWarningInMeshGltf) {
  REQUIRE_TOOL(gltf_transform, "gltf-transform");
  for (const fs::path& file : {dir_ / "glb" / "scene_mesh.glb", dir_ / "glb" / "object_1_mesh.glb",
                              dir_ / "gltf" / "object_2_mesh.gltf", dir_ / "gltf" / "scene_mesh.gltf"}) {
    const auto r = RunCommand(gltf_transform + " validate " + file.string() + " --format csv");
    std::size_t messages = 0;
    for (const std::string& line : Lines(r.output)) {
      // code,message,severity,pointer
      const auto fields = [&] {
        std::vector<std::string> out;
        std::stringstream in(line);
        for (std::string v; std::getline(in, v, ',');) out.push_back(v);
        return out;
      }();
      if (fields.size() < 4 || fields[0] == "code") continue;
      ++messages;
      const std::string& severity = fields[fields.size() - 2];
      EXPECT_TRUE(severity == "2" || severity == "3") << file << ": " << line;
      // What it may say: it does not know the two id extensions, so it cannot see that their
      // property table uses the buffer views it holds.
      EXPECT_TRUE(fields[0] == "UNSUPPORTED_EXTENSION" || (fields[0] == "UNUSED_OBJECT" && line.find("/bufferViews/") != std::string::npos))
          << file << ": " << line;
    }
    EXPECT_GT(messages, 0u) << r.output;  // the two UNSUPPORTED_EXTENSION infos at least
    EXPECT_EQ(r.output.find("Validation detected errors"), std::string::npos) << file << "\n" << r.output;
  }
}

TEST_F(ThirdPartyMeshReaders, ThreeGltfLoaderReadsEveryObjectMesh) {
  REQUIRE_MODULE("three");
  const nlohmann::json read = RunReader("read_gltf.mjs", dir_ / "glb" / "scene_mesh.glb");
  ASSERT_EQ(read["meshes"].size(), 2u);
  for (int o = 0; o < 2; ++o) {
    const auto& mesh = read["meshes"][o];
    EXPECT_EQ(mesh["name"], scene_->objects()[o].name);
    EXPECT_EQ(mesh["first_id"], o + 1);
    EXPECT_EQ(mesh["extras"]["id"], o + 1);
    EXPECT_GT(mesh["vertices"].get<int>(), 500);
    // dc (1, 0, -1): display (0.782, 0.5, 0.218), linear (0.574, 0.214, 0.039); a mesh vertex
    // colour is interpolated from neighbouring Gaussians of that one colour.
    EXPECT_NEAR(mesh["first_colour"][0].get<double>(), 0.574, 0.01);
    EXPECT_NEAR(mesh["first_colour"][1].get<double>(), 0.214, 0.01);
  }
}

TEST_F(ThirdPartyMeshReaders, BlenderImportsTheSceneMeshWithAnObjectPerId) {
  REQUIRE_PROGRAM(blender, "blender");
  const auto r = RunCommand("timeout 300 " + blender + " -b --factory-startup --python-exit-code 1 --python " +
                            (kReaders / "blender_import_gltf.py").string() + " -- " +
                            (dir_ / "glb" / "scene_mesh.glb").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  nlohmann::json read;
  for (const std::string& line : Lines(r.output)) {
    if (line.rfind("CCGS_BLENDER ", 0) == 0) read = nlohmann::json::parse(line.substr(13));
  }
  ASSERT_EQ(read.size(), 2u) << r.output;
  for (int o = 0; o < 2; ++o) {
    EXPECT_EQ(read[o]["name"], scene_->objects()[o].name);
    EXPECT_EQ(read[o]["id"], o + 1);
    EXPECT_GT(read[o]["polygons"].get<int>(), 1000);
    const auto& attributes = read[o]["attributes"];
    EXPECT_NE(std::find(attributes.begin(), attributes.end(), "Col"), attributes.end()) << "no vertex colours";
  }
}

// One object of a z-up field, exported as a splat PLY, a splat GLB, a mesh GLB and a mesh OBJ and
// imported into Blender (z up) through each format's importer with its default axis settings: all
// four land in one world box (within 2 cm), the field's own box. Before the up axis the GLBs lay
// 90 degrees from the PLY and the OBJ upside down from the GLBs.
TEST(ThirdPartyUpAxis, BlenderPlacesEveryExportOfAnObjectInOneWorldBox) {
  REQUIRE_PROGRAM(blender, "blender");
  const fs::path dir = FreshDir("third_party_up");
  scene::SceneGraph scene = testing::SphereScene(1500);
  scene.set_up({{0, 0, 1}, "option"});
  ExportOptions options;
  options.per_object = true;
  options.mesh.poisson_depth = 7;
  options.out_dir = dir / "splats";
  ExportScene(scene, {"ply", "glb"}, options);
  for (const char* extension : {"glb", "obj"}) {
    options.out_dir = dir / extension;
    options.mesh.extension = extension;
    ExportScene(scene, {"mesh"}, options);
  }
  const std::vector<fs::path> files = {dir / "splats" / "object_1.ply", dir / "splats" / "object_1.glb",
                                       dir / "glb" / "object_1_mesh.glb", dir / "obj" / "object_1_mesh.obj"};
  std::string command = "timeout 300 " + blender + " -b --factory-startup --python-exit-code 1 --python " +
                        (kReaders / "blender_world_box.py").string() + " --";
  for (const fs::path& f : files) command += " " + f.string();
  const auto r = RunCommand(command);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  nlohmann::json boxes;
  for (const std::string& line : Lines(r.output)) {
    if (line.rfind("CCGS_BOXES ", 0) == 0) boxes = nlohmann::json::parse(line.substr(11));
  }
  ASSERT_EQ(boxes.size(), files.size()) << r.output;
  const scene::Bounds& truth = scene.Object(1).bounds;  // the field's box; Blender is z-up like the field
  for (const fs::path& f : files) {
    const auto& box = boxes[f.string()];
    ASSERT_GT(box["vertices"].get<int>(), 100) << f;
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(box["min"][a].get<double>(), truth.min[a], 0.02) << f << " axis " << a;
      EXPECT_NEAR(box["max"][a].get<double>(), truth.max[a], 0.02) << f << " axis " << a;
    }
  }
  if (!HasFailure()) fs::remove_all(dir);
}

TEST_F(ThirdPartyMeshReaders, CloudCompareKeepsTheMeshIdAsAScalarField) {
  REQUIRE_PROGRAM(cloudcompare, "CloudCompare");
  const fs::path asc = dir_ / "cc_mesh.asc";
  const auto r = RunCommand("QT_QPA_PLATFORM=offscreen timeout 120 " + cloudcompare + " -SILENT -AUTO_SAVE OFF -O " +
                            (dir_ / "ply" / "object_2_mesh.ply").string() +
                            " -EXTRACT_VERTICES -C_EXPORT_FMT ASC -ADD_HEADER -SAVE_CLOUDS FILE " + asc.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(asc);
  std::string header;
  std::getline(in, header);  // "//X Y Z R G B label Nx Ny Nz"
  std::vector<std::string> columns;
  {
    std::stringstream cells(header.substr(2));
    for (std::string c; cells >> c;) columns.push_back(c);
  }
  const auto label = std::find(columns.begin(), columns.end(), "label") - columns.begin();
  ASSERT_LT(label, static_cast<long>(columns.size())) << header << "\n" << r.output;
  std::size_t rows = 0;
  for (std::string line; std::getline(in, line); ++rows) {
    std::stringstream cells(line);
    std::vector<double> v;
    for (double x; cells >> x;) v.push_back(x);
    ASSERT_EQ(v.size(), columns.size()) << line;
    ASSERT_EQ(v[label], 2.0) << line;
  }
  EXPECT_GT(rows, 500u);
}

}  // namespace
}  // namespace ccgs::exporters
