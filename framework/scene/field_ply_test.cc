#include "framework/scene/field_ply.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "framework/core/check.h"
#include "framework/io/ply.h"
#include "framework/scene/field_from_point_cloud.h"
#include "tests/support/field_expectations.h"

namespace ccgs::scene {
namespace {
namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("ccgs_field_ply_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void ExpectSameField(const sdk::GaussianField& a, const sdk::GaussianField& b) {
  test::ExpectSameGeometryAndColour(a, b);
  EXPECT_EQ(a.identity_dim, b.identity_dim);
  EXPECT_EQ(a.identity, b.identity);
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.classifier_weights, b.classifier_weights);
  EXPECT_EQ(a.classifier_bias, b.classifier_bias);
  EXPECT_EQ(a.class_labels, b.class_labels);
}

class FieldPlyDegree : public testing::TestWithParam<int> {};

TEST_P(FieldPlyDegree, RoundTripIsExact) {
  const fs::path dir = TempDir("degree" + std::to_string(GetParam()));
  RandomFieldOptions o;
  o.gaussians = 500;
  o.sh_degree = GetParam();
  const sdk::GaussianField field = RandomField(o);
  FieldMetadata meta;
  meta.class_names = {{1, "table"}, {3, "lamp shade"}};
  WriteFieldPly(dir / "field.ply", field, {}, &meta);
  EXPECT_TRUE(fs::exists(dir / "field.field.json"));
  FieldMetadata back_meta;
  const sdk::GaussianField back = ReadFieldPly(dir / "field.ply", &back_meta);
  ExpectSameField(field, back);
  EXPECT_EQ(back_meta.class_names, meta.class_names);
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(AllDegrees, FieldPlyDegree, testing::Values(0, 1, 2, 3));

TEST(FieldPly, ColumnsFollowThe3dgsLayoutThenLabelThenIdentity) {
  const fs::path dir = TempDir("layout");
  RandomFieldOptions o;
  o.gaussians = 50;
  o.sh_degree = 3;
  sdk::GaussianField field = RandomField(o);
  field.sh[7 * 48 + 2 * 3 + 1] = 42.5f;  // Gaussian 7, coefficient 2 (l=1, m=0), green
  WriteFieldPly(dir / "f.ply", field);
  const io::PlyData ply = io::ReadPly(dir / "f.ply");
  const auto& props = ply.Element("vertex").properties();
  ASSERT_EQ(props.size(), 62u + 1 + 16);
  std::vector<std::string> expected = {"x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"};
  for (int i = 0; i < 45; ++i) expected.push_back("f_rest_" + std::to_string(i));
  for (const char* n : {"opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3", "label"}) {
    expected.push_back(n);
  }
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(props[i].name, expected[i]);
    EXPECT_EQ(props[i].type(), expected[i] == "label" ? io::PlyType::kInt32 : io::PlyType::kFloat32) << expected[i];
  }
  EXPECT_EQ(props[62 + 1].name, "obj_dc_0");
  // Channel-major f_rest: green block starts at 15; coefficient 2 is the second of the block.
  EXPECT_EQ(ply.Element("vertex").Get<float>("f_rest_16")[7], 42.5f);
  EXPECT_EQ(ply.Element("vertex").GetInt("label"), field.labels);
  fs::remove_all(dir);
}

TEST(FieldPly, SubsetAndNoSidecarWhenNothingToSay) {
  const fs::path dir = TempDir("subset");
  RandomFieldOptions o;
  o.gaussians = 100;
  sdk::GaussianField field = RandomField(o);
  WriteFieldPly(dir / "f.ply", field);
  ASSERT_TRUE(fs::exists(dir / "f.field.json"));
  field.class_labels.clear();
  field.classifier_bias.clear();
  field.classifier_weights.clear();
  const std::vector<std::uint32_t> pick = {5, 2, 99};
  WriteFieldPly(dir / "f.ply", field, {}, nullptr, &pick);
  EXPECT_FALSE(fs::exists(dir / "f.field.json")) << "a stale sidecar must be removed";
  const sdk::GaussianField back = ReadFieldPly(dir / "f.ply");
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back.means[3 * 1 + 2], field.means[3 * 2 + 2]);
  EXPECT_EQ(back.labels[2], field.labels[99]);
  EXPECT_TRUE(back.class_labels.empty());
  fs::remove_all(dir);
}

TEST(FieldPly, MissingColumnNamesTheFileAndColumn) {
  const fs::path dir = TempDir("missing");
  io::PlyElement vertex("vertex", 2);
  vertex.Add("x", std::vector<float>{0, 1}).Add("y", std::vector<float>{0, 1}).Add("z", std::vector<float>{0, 1});
  io::PlyData ply;
  ply.elements.push_back(std::move(vertex));
  io::WritePly(dir / "points.ply", ply);
  try {
    ReadFieldPly(dir / "points.ply");
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("points.ply"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'f_dc_0'"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ccgs::scene
