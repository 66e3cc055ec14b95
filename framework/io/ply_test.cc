#include "framework/io/ply.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "framework/core/check.h"
#include "framework/core/timer.h"

namespace ccgs::io {
namespace {
namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("ccgs_ply_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

PlyData SmallMesh() {
  PlyElement vertex("vertex", 4);
  vertex.Add("x", std::vector<float>{0, 1, 0, 1})
      .Add("y", std::vector<float>{0, 0, 1, 1})
      .Add("z", std::vector<float>{0.5f, -0.5f, 2, 3})
      .Add("red", std::vector<std::uint8_t>{255, 0, 10, 20})
      .Add<std::int32_t>("label", {7, -1, 0, 100000});
  PlyElement face("face", 2);
  face.AddList<std::int32_t>("vertex_indices", {0, 1, 2, 1, 3, 2}, 3);
  PlyData ply;
  ply.comments.push_back("test mesh");
  ply.elements.push_back(std::move(vertex));
  ply.elements.push_back(std::move(face));
  return ply;
}

void ExpectSmallMesh(const PlyData& ply) {
  const PlyElement& v = ply.Element("vertex");
  EXPECT_EQ(v.rows(), 4u);
  EXPECT_EQ(v.Get<float>("z"), (std::vector<float>{0.5f, -0.5f, 2, 3}));
  EXPECT_EQ(v.Get<std::uint8_t>("red")[0], 255);
  EXPECT_EQ(v.Get<std::int32_t>("label"), (std::vector<std::int32_t>{7, -1, 0, 100000}));
  EXPECT_EQ(v.GetFloat("label")[3], 100000.0f);
  const PlyProperty& f = ply.Element("face").Property("vertex_indices");
  EXPECT_TRUE(f.is_list);
  EXPECT_EQ(f.offsets, (std::vector<std::uint32_t>{0, 3, 6}));
  EXPECT_EQ(std::get<std::vector<std::int32_t>>(f.values), (std::vector<std::int32_t>{0, 1, 2, 1, 3, 2}));
  ASSERT_EQ(ply.comments.size(), 1u);
  EXPECT_EQ(ply.comments[0], "test mesh");
}

TEST(Ply, BinaryAsciiAndBigEndianRoundTrips) {
  const fs::path dir = TempDir("roundtrip");
  const PlyData ply = SmallMesh();
  WritePly(dir / "le.ply", ply);
  WritePly(dir / "ascii.ply", ply, PlyFormat::kAscii);
  WritePly(dir / "be.ply", ply, PlyFormat::kBinaryBigEndian);
  ExpectSmallMesh(ReadPly(dir / "le.ply"));
  ExpectSmallMesh(ReadPly(dir / "ascii.ply"));
  ExpectSmallMesh(ReadPly(dir / "be.ply"));
  EXPECT_EQ(ReadPly(dir / "ascii.ply").format, PlyFormat::kAscii);
  // Classic type names in the header, as the web viewers require.
  const std::string text = ReadText(dir / "le.ply");
  EXPECT_NE(text.find("format binary_little_endian 1.0\n"), std::string::npos);
  EXPECT_NE(text.find("property float x\n"), std::string::npos);
  EXPECT_NE(text.find("property uchar red\n"), std::string::npos);
  EXPECT_NE(text.find("property int label\n"), std::string::npos);
  EXPECT_NE(text.find("property list uchar int vertex_indices\n"), std::string::npos);
  EXPECT_EQ(text.find("float32"), std::string::npos);
  // The header alone lists the properties without values.
  const PlyData header = ReadPlyHeader(dir / "le.ply");
  EXPECT_EQ(header.Element("vertex").rows(), 4u);
  EXPECT_EQ(header.Element("vertex").Property("label").type(), PlyType::kInt32);
  fs::remove_all(dir);
}

TEST(Ply, ReadsForeignAsciiWithOtherTypeNames) {
  const fs::path dir = TempDir("foreign");
  std::ofstream(dir / "a.ply") << "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nelement vertex 2\r\n"
                                  "property float32 x\r\nproperty float32 y\r\nproperty float32 z\r\n"
                                  "property uint16 label\r\nend_header\r\n1 2 3 4\r\n-1e-3 5 6 65535\r\n";
  const PlyData ply = ReadPly(dir / "a.ply");
  EXPECT_EQ(ply.Element("vertex").Get<float>("x")[1], -1e-3f);
  EXPECT_EQ(ply.Element("vertex").GetInt("label"), (std::vector<std::int32_t>{4, 65535}));
  fs::remove_all(dir);
}

TEST(Ply, ErrorsNameFileElementAndProperty) {
  const fs::path dir = TempDir("errors");
  WritePly(dir / "m.ply", SmallMesh());
  const PlyData ply = ReadPly(dir / "m.ply");
  try {
    ply.Element("vertex").Get<float>("opacity");
    FAIL();
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("m.ply"), std::string::npos) << m;
    EXPECT_NE(m.find("opacity"), std::string::npos) << m;
  }
  EXPECT_THROW(ply.Element("vertex").Get<float>("label"), InputError);  // stored as int
  EXPECT_THROW(ply.Element("edge"), InputError);

  // Truncated binary data.
  const std::string text = ReadText(dir / "m.ply");
  std::ofstream(dir / "cut.ply", std::ios::binary) << text.substr(0, text.size() - 20);
  try {
    ReadPly(dir / "cut.ply");
    FAIL();
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("cut.ply"), std::string::npos) << m;
    EXPECT_NE(m.find("truncated"), std::string::npos) << m;
  }
  std::ofstream(dir / "notply.ply") << "solid cube\n";
  EXPECT_THROW(ReadPly(dir / "notply.ply"), InputError);
  std::ofstream(dir / "type.ply") << "ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n1\n";
  try {
    ReadPly(dir / "type.ply");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("half"), std::string::npos) << e.what();
  }
  // Building an element with a wrong-length column is refused at once.
  PlyElement v("vertex", 3);
  EXPECT_THROW(v.Add("x", std::vector<float>{1, 2}), Error);
  fs::remove_all(dir);
}

TEST(Ply, SegmentedPointCloudRoundTrip) {
  const fs::path dir = TempDir("cloud");
  sdk::SegmentedPointCloud cloud;
  cloud.xyz = {1, 2, 3, 4, 5, 6};
  cloud.rgb = {10, 20, 30, 40, 50, 60};
  cloud.labels = {3, 0};
  WriteSegmentedPointCloudPly(dir / "c.ply", cloud);
  const sdk::SegmentedPointCloud back = ReadSegmentedPointCloudPly(dir / "c.ply");
  EXPECT_EQ(back.xyz, cloud.xyz);
  EXPECT_EQ(back.rgb, cloud.rgb);
  EXPECT_EQ(back.labels, cloud.labels);
  fs::remove_all(dir);
}

// A 3DGS-sized file: 62 float properties. 200k rows keeps the test quick; the full 1M-row figure
// is measured by the same code at larger n.
TEST(Ply, WritesAndReadsManyFloatColumnsQuickly) {
  const fs::path dir = TempDir("splat");
  const std::size_t n = 200000;
  PlyElement vertex("vertex", n);
  for (int c = 0; c < 62; ++c) {
    std::vector<float> column(n);
    for (std::size_t i = 0; i < n; ++i) column[i] = static_cast<float>(i) * 0.5f + static_cast<float>(c);
    std::string name = "p";
    name += std::to_string(c);
    vertex.Add(std::move(name), std::move(column));
  }
  PlyData ply;
  ply.elements.push_back(std::move(vertex));
  core::Timer timer;
  WritePly(dir / "s.ply", ply);
  const double write_s = timer.Seconds();
  timer.Restart();
  const PlyData back = ReadPly(dir / "s.ply");
  const double read_s = timer.Seconds();
  EXPECT_EQ(fs::file_size(dir / "s.ply"), n * 62 * 4 + ReadText(dir / "s.ply").find("end_header\n") + 11);
  EXPECT_EQ(back.Element("vertex").Get<float>("p61")[n - 1], static_cast<float>(n - 1) * 0.5f + 61);
  EXPECT_EQ(back.Element("vertex").Get<float>("p0")[12345], 12345 * 0.5f);
  std::printf("200k x 62 floats: write %.3f s, read %.3f s\n", write_s, read_s);
  EXPECT_LT(write_s, 2.0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ccgs::io
