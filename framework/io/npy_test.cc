#include "framework/io/npy.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "framework/core/check.h"

namespace ccgs::io {
namespace {
namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("ccgs_npy_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Writes a file the way numpy.save does for a hand-made header.
void WriteRaw(const fs::path& path, const std::string& dict, const std::string& data, int version = 1) {
  std::string header = dict;
  const std::size_t prefix = version == 1 ? 10 : 12;
  header.append((64 - (prefix + header.size() + 1) % 64) % 64, ' ');
  header.push_back('\n');
  std::ofstream out(path, std::ios::binary);
  out.write("\x93NUMPY", 6);
  out.put(static_cast<char>(version));
  out.put(0);
  const std::uint32_t len = static_cast<std::uint32_t>(header.size());
  out.put(static_cast<char>(len & 0xFF));
  out.put(static_cast<char>(len >> 8));
  if (version != 1) {
    out.put(0);
    out.put(0);
  }
  out << header << data;
}

std::string ErrorOf(const fs::path& path) {
  try {
    ReadNpy(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Npy, RoundTripEveryDtype) {
  const fs::path dir = TempDir("roundtrip");
  const std::vector<float> f = {1.5f, -2.25f, 3.0f, 4.0f, 5.0f, 6.0f};
  WriteNpy(dir / "f.npy", f, {2, 3});
  NpyArray a = ReadNpy(dir / "f.npy");
  EXPECT_EQ(a.dtype, NpyDtype::kFloat32);
  EXPECT_EQ(a.shape, (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ(a.Values<float>(), f);
  EXPECT_THROW(a.Values<double>(), Error);
  EXPECT_EQ(a.AsDouble()[1], -2.25);
  // The header is padded so the data starts at a multiple of 64 bytes.
  EXPECT_EQ((fs::file_size(dir / "f.npy") - f.size() * 4) % 64, 0u);

  WriteNpy(dir / "d.npy", std::vector<double>{1e300, -1}, {2});
  EXPECT_EQ(ReadNpy(dir / "d.npy").Values<double>()[0], 1e300);
  WriteNpy(dir / "i.npy", std::vector<std::int32_t>{-7, 8, 9}, {3, 1});
  EXPECT_EQ(ReadNpy(dir / "i.npy").AsFloat()[0], -7.0f);
  WriteNpy(dir / "u8.npy", std::vector<std::uint8_t>{255, 0}, {1, 2});
  EXPECT_EQ(ReadNpy(dir / "u8.npy").Values<std::uint8_t>()[0], 255);
  WriteNpy(dir / "u16.npy", std::vector<std::uint16_t>{65535}, {1});
  EXPECT_EQ(ReadNpy(dir / "u16.npy").Values<std::uint16_t>()[0], 65535);
  WriteNpy(dir / "i64.npy", std::vector<std::int64_t>{1ll << 40}, {});
  NpyArray scalar = ReadNpy(dir / "i64.npy");
  EXPECT_TRUE(scalar.shape.empty());
  EXPECT_EQ(scalar.Values<std::int64_t>()[0], 1ll << 40);
  fs::remove_all(dir);
}

TEST(Npy, ReadsVersionTwoAndNumpyStyleHeaders) {
  const fs::path dir = TempDir("v2");
  const float v[3] = {1, 2, 3};
  WriteRaw(dir / "v2.npy", "{'descr': '<f4', 'fortran_order': False, 'shape': (3,), }",
           std::string(reinterpret_cast<const char*>(v), 12), 2);
  EXPECT_EQ(ReadNpy(dir / "v2.npy").Values<float>(), (std::vector<float>{1, 2, 3}));
  fs::remove_all(dir);
}

TEST(Npy, RefusesBadFilesNamingThem) {
  const fs::path dir = TempDir("bad");
  const std::string four_floats(16, '\0');
  WriteRaw(dir / "fortran.npy", "{'descr': '<f4', 'fortran_order': True, 'shape': (2, 2), }", four_floats);
  std::string m = ErrorOf(dir / "fortran.npy");
  EXPECT_NE(m.find("fortran.npy"), std::string::npos) << m;
  EXPECT_NE(m.find("fortran"), std::string::npos) << m;

  WriteRaw(dir / "complex.npy", "{'descr': '<c8', 'fortran_order': False, 'shape': (2,), }", four_floats);
  m = ErrorOf(dir / "complex.npy");
  EXPECT_NE(m.find("complex.npy"), std::string::npos) << m;
  EXPECT_NE(m.find("<c8"), std::string::npos) << m;

  WriteRaw(dir / "big.npy", "{'descr': '>f4', 'fortran_order': False, 'shape': (4,), }", four_floats);
  m = ErrorOf(dir / "big.npy");
  EXPECT_NE(m.find("big-endian"), std::string::npos) << m;

  WriteRaw(dir / "short.npy", "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", four_floats);
  m = ErrorOf(dir / "short.npy");
  EXPECT_NE(m.find("short.npy"), std::string::npos) << m;
  EXPECT_NE(m.find("truncated"), std::string::npos) << m;

  { std::ofstream(dir / "text.npy") << "hello"; }
  m = ErrorOf(dir / "text.npy");
  EXPECT_NE(m.find("text.npy"), std::string::npos) << m;
  EXPECT_NE(m.find("magic"), std::string::npos) << m;

  m = ErrorOf(dir / "absent.npy");
  EXPECT_NE(m.find("absent.npy"), std::string::npos) << m;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ccgs::io
