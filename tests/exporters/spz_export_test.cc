// SPZ export decoded here by the format's own rules (the third-party decoders run in
// third_party_readers_test): header, counts, the RUB frame, the order by object and the
// quantisation error of every attribute against the field, printed as a table.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#include "exporters/registry/registry.h"
#include "exporters/spz/spz_exporter.h"
#include "framework/core/check.h"
#include "tests/exporters/export_test_util.h"

namespace ccgs::exporters {
namespace {
namespace fs = std::filesystem;

std::vector<std::uint8_t> Gunzip(const fs::path& path) {
  gzFile in = gzopen(path.string().c_str(), "rb");
  EXPECT_NE(in, nullptr) << path;
  std::vector<std::uint8_t> out;
  std::uint8_t buffer[1 << 16];
  int n;
  while ((n = gzread(in, buffer, sizeof(buffer))) > 0) out.insert(out.end(), buffer, buffer + n);
  gzclose(in);
  return out;
}

// A decoded SPZ, converted back to the field's axes (RUB -> RDF is the same 180 degrees about x).
struct Decoded {
  std::uint32_t version = 0, count = 0;
  int sh_degree = 0, fractional_bits = 0;
  std::vector<float> xyz, alpha, dc, log_scale, wxyz, sh;  // sh: [count * 15 * 3] coefficient-major
};

Decoded Decode(const fs::path& path) {
  const auto bytes = Gunzip(path);
  Decoded d;
  std::uint32_t magic;
  std::memcpy(&magic, bytes.data(), 4);
  EXPECT_EQ(magic, 0x5053474eu);
  std::memcpy(&d.version, bytes.data() + 4, 4);
  std::memcpy(&d.count, bytes.data() + 8, 4);
  d.sh_degree = bytes[12];
  d.fractional_bits = bytes[13];
  const std::size_t n = d.count, rest = d.sh_degree == 3 ? 15 : d.sh_degree == 2 ? 8 : d.sh_degree == 1 ? 3 : 0;
  EXPECT_EQ(bytes.size(), 16 + n * (9 + 1 + 3 + 3 + 4 + rest * 3)) << path;
  const std::uint8_t* p = bytes.data() + 16;
  const float flip[3] = {1, -1, -1};
  for (std::size_t i = 0; i < n * 3; ++i, p += 3) {
    std::int32_t v = p[0] | p[1] << 8 | p[2] << 16;
    if (v & 0x800000) v |= static_cast<std::int32_t>(0xff000000u);
    d.xyz.push_back(flip[i % 3] * static_cast<float>(v) / static_cast<float>(1 << d.fractional_bits));
  }
  for (std::size_t i = 0; i < n; ++i, ++p) d.alpha.push_back(*p / 255.0f);
  for (std::size_t i = 0; i < n * 3; ++i, ++p) d.dc.push_back((*p / 255.0f - 0.5f) / 0.15f);
  for (std::size_t i = 0; i < n * 3; ++i, ++p) d.log_scale.push_back(*p / 16.0f - 10.0f);
  for (std::size_t i = 0; i < n; ++i, p += 4) {
    const std::uint32_t packed = p[0] | p[1] << 8 | p[2] << 16 | static_cast<std::uint32_t>(p[3]) << 24;
    const int largest = static_cast<int>(packed >> 30);
    float q[4];  // x y z w
    std::uint32_t bits = packed;
    float sum = 0;
    for (int c = 3; c >= 0; --c) {
      if (c == largest) continue;
      const float magnitude = static_cast<float>(bits & 511) / 511.0f * 0.70710678f;
      q[c] = (bits >> 9 & 1) ? -magnitude : magnitude;
      sum += q[c] * q[c];
      bits >>= 10;
    }
    q[largest] = std::sqrt(std::max(0.0f, 1 - sum));
    // RUB -> RDF: R q R^T with R = diag(1, -1, -1), as the SPZ library converts.
    d.wxyz.insert(d.wxyz.end(), {q[3], q[0], -q[1], -q[2]});
  }
  // The SH of a 180-degree turn about x: a sign per basis function.
  const int sign[15] = {-1, -1, 1, -1, 1, 1, -1, 1, -1, 1, -1, -1, 1, -1, 1};
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < rest; ++k) {
      for (int c = 0; c < 3; ++c, ++p) d.sh.push_back(sign[k] * (*p - 128.0f) / 128.0f);
    }
  }
  return d;
}

TEST(SpzExport, DecodesToTheFieldWithinTheQuantisation) {
  const fs::path dir = testing::FreshDir("spz");
  const scene::SceneGraph scene = testing::TestScene(3000);
  ExportOptions options;
  options.out_dir = dir;
  options.per_object = true;
  const auto summary = ExportScene(scene, {"spz"}, options);
  ASSERT_EQ(summary.files.size(), 4u);

  const Decoded d = Decode(dir / "scene.spz");
  EXPECT_EQ(d.version, 3u);
  EXPECT_EQ(d.sh_degree, 3);
  EXPECT_EQ(d.fractional_bits, 12);
  ASSERT_EQ(d.count, scene.field().size());
  // Order: objects, then unlabelled.
  std::vector<std::uint32_t> order;
  for (const auto& node : scene.objects()) order.insert(order.end(), node.gaussians.begin(), node.gaussians.end());
  order.insert(order.end(), scene.unlabelled().gaussians.begin(), scene.unlabelled().gaussians.end());

  const auto& f = scene.field();
  double e_pos = 0, e_alpha = 0, e_dc = 0, e_scale = 0, e_angle = 0, e_sh1 = 0, e_sh23 = 0;
  for (std::size_t j = 0; j < d.count; ++j) {
    const std::size_t i = order[j];
    for (int a = 0; a < 3; ++a) {
      e_pos = std::max(e_pos, std::abs(double(d.xyz[j * 3 + a]) - f.means[i * 3 + a]));
      e_dc = std::max(e_dc, std::abs(double(d.dc[j * 3 + a]) - f.sh[i * 48 + a]));
      e_scale = std::max(e_scale, std::abs(double(d.log_scale[j * 3 + a]) - f.log_scales[i * 3 + a]));
    }
    e_alpha = std::max(e_alpha, std::abs(double(d.alpha[j]) - 1 / (1 + std::exp(-double(f.opacity_logits[i])))));
    const float* q = &f.rotations[i * 4];
    const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    double dot = 0;
    for (int a = 0; a < 4; ++a) dot += d.wxyz[j * 4 + a] * q[a] / norm;
    e_angle = std::max(e_angle, 2 * std::acos(std::min(1.0, std::abs(dot))) * 180 / M_PI);
    for (int k = 0; k < 15; ++k) {
      for (int c = 0; c < 3; ++c) {
        const double v = std::clamp(double(f.sh[i * 48 + (k + 1) * 3 + c]), -1.0, 127.0 / 128);
        const double e = std::abs(d.sh[(j * 15 + k) * 3 + c] - v);
        (k < 3 ? e_sh1 : e_sh23) = std::max(k < 3 ? e_sh1 : e_sh23, e);
      }
    }
  }
  std::printf("SPZ max error against the field (%u Gaussians, %ju bytes vs %ju for the 3DGS PLY of the same Gaussians):\n"
              "  position %.2e (units)  opacity %.4f  SH DC %.4f  log-scale %.4f  rotation %.3f deg  SH deg 1 %.4f  SH deg 2-3 %.4f\n",
              d.count, static_cast<std::uintmax_t>(fs::file_size(dir / "scene.spz")),
              static_cast<std::uintmax_t>(d.count) * (62 + 1) * 4, e_pos, e_alpha, e_dc, e_scale, e_angle, e_sh1, e_sh23);
  EXPECT_LE(e_pos, 0.5 / 4096 + 1e-6);             // half a fixed-point step
  EXPECT_LE(e_alpha, 0.5 / 255 + 1e-6);
  EXPECT_LE(e_dc, 0.5 / 255 / 0.15 + 1e-5);
  EXPECT_LE(e_scale, 0.5 / 16 + 1e-6);
  EXPECT_LE(e_angle, 0.5);
  EXPECT_LE(e_sh1, 4.5 / 128);                    // buckets of 8 steps of 1/128
  EXPECT_LE(e_sh23, 8.5 / 128);

  // Per-object files hold one object each.
  for (const auto& node : scene.objects()) {
    const Decoded o = Decode(dir / ("object_" + std::to_string(node.id) + ".spz"));
    ASSERT_EQ(o.count, node.count());
    EXPECT_NEAR(o.xyz[1], f.means[node.gaussians[0] * 3 + 1], 1.0 / 4096);
  }
  fs::remove_all(dir);
}

TEST(SpzExport, LargeScenesUseFewerFractionalBitsAndBadInputIsRefused) {
  const fs::path dir = testing::FreshDir("spz_range");
  scene::SceneGraph scene = testing::TestScene(200);
  sdk::GaussianField far = scene.field();
  far.means[0] = 5000.0f;  // beyond +-2048 at 12 fractional bits
  WriteSpz(dir / "far.spz", far, std::vector<std::uint32_t>{0, 1, 2});
  const Decoded d = Decode(dir / "far.spz");
  EXPECT_EQ(d.fractional_bits, 10);
  EXPECT_NEAR(d.xyz[0], 5000.0f, 1.0 / 1024);
  far.means[0] = NAN;
  try {
    WriteSpz(dir / "nan.spz", far, std::vector<std::uint32_t>{0});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nan.spz: a Gaussian position is not finite"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "nan.spz"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ccgs::exporters
