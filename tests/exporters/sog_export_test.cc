// SOG export opened here by the format's own rules (splat-transform reads it in
// third_party_readers_test): a zip of stored entries, meta.json with the count and codebooks,
// WebP images decoded by libwebp, the object id of every Gaussian in ids.webp, and the
// quantisation error of each attribute against the field.
#include <gtest/gtest.h>
#include <webp/decode.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "exporters/registry/registry.h"
#include "exporters/sog/sog_exporter.h"
#include "framework/core/check.h"
#include "tests/exporters/export_test_util.h"

namespace ccgs::exporters {
namespace {
namespace fs = std::filesystem;

// The entries of a zip whose entries are stored (method 0), by walking its local headers.
std::map<std::string, std::string> ReadStoredZip(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  std::map<std::string, std::string> entries;
  std::size_t at = 0;
  auto u16 = [&](std::size_t o) { return static_cast<std::uint32_t>(static_cast<std::uint8_t>(bytes[o]) | static_cast<std::uint8_t>(bytes[o + 1]) << 8); };
  auto u32 = [&](std::size_t o) { return u16(o) | u16(o + 2) << 16; };
  while (at + 30 <= bytes.size() && u32(at) == 0x04034b50u) {
    EXPECT_EQ(u16(at + 8), 0u) << "entry not stored";
    const std::uint32_t size = u32(at + 18), name_length = u16(at + 26), extra = u16(at + 28);
    const std::string name = bytes.substr(at + 30, name_length);
    entries[name] = bytes.substr(at + 30 + name_length + extra, size);
    at += 30 + name_length + extra + size;
  }
  EXPECT_EQ(u32(at), 0x02014b50u) << "no central directory after the entries";
  return entries;
}

std::vector<std::uint8_t> DecodeWebp(const std::string& bytes, int* width, int* height) {
  std::uint8_t* rgba = WebPDecodeRGBA(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), width, height);
  EXPECT_NE(rgba, nullptr);
  std::vector<std::uint8_t> out(rgba, rgba + static_cast<std::size_t>(*width) * *height * 4);
  WebPFree(rgba);
  return out;
}

TEST(SogExport, ZipOfWebpImagesWithTheObjectIdOfEveryGaussian) {
  const fs::path dir = testing::FreshDir("sog");
  const scene::SceneGraph scene = testing::TestScene(3000);
  ExportOptions options;
  options.out_dir = dir;
  options.per_object = true;
  ASSERT_EQ(ExportScene(scene, {"sog"}, options).files.size(), 4u);

  auto entries = ReadStoredZip(dir / "scene.sog");
  for (const char* name : {"meta.json", "means_l.webp", "means_u.webp", "quats.webp", "scales.webp", "sh0.webp", "ids.webp"}) {
    ASSERT_TRUE(entries.count(name)) << name;
  }
  const auto meta = nlohmann::json::parse(entries["meta.json"]);
  EXPECT_EQ(meta["version"], 2);
  ASSERT_EQ(meta["count"], scene.field().size());
  EXPECT_EQ(meta["scales"]["codebook"].size(), 256u);
  EXPECT_EQ(meta["ccgs"]["objectIds"]["files"][0], "ids.webp");
  EXPECT_FALSE(meta.contains("shN"));

  std::vector<std::uint32_t> order;
  for (const auto& node : scene.objects()) order.insert(order.end(), node.gaussians.begin(), node.gaussians.end());
  order.insert(order.end(), scene.unlabelled().gaussians.begin(), scene.unlabelled().gaussians.end());
  int width = 0, height = 0;
  const auto ids = DecodeWebp(entries["ids.webp"], &width, &height);
  ASSERT_GE(static_cast<std::size_t>(width) * height, order.size());
  EXPECT_EQ(width % 4, 0);
  const auto sh0 = DecodeWebp(entries["sh0.webp"], &width, &height);
  const auto scales = DecodeWebp(entries["scales.webp"], &width, &height);
  const auto lo = DecodeWebp(entries["means_l.webp"], &width, &height);
  const auto hi = DecodeWebp(entries["means_u.webp"], &width, &height);
  const auto& f = scene.field();
  double e_pos = 0, e_scale = 0, e_dc = 0, e_alpha = 0;
  for (std::size_t j = 0; j < order.size(); ++j) {
    const std::size_t i = order[j];
    ASSERT_EQ(ids[j * 4] | ids[j * 4 + 1] << 8 | ids[j * 4 + 2] << 16, f.labels[i]) << "Gaussian " << j;
    for (int a = 0; a < 3; ++a) {
      const double t = (lo[j * 4 + a] | hi[j * 4 + a] << 8) / 65535.0;
      const double mn = meta["means"]["mins"][a], mx = meta["means"]["maxs"][a];
      const double v = mn + (mx - mn) * t;
      const double x = std::copysign(std::expm1(std::abs(v)), v);
      e_pos = std::max(e_pos, std::abs(x - f.means[i * 3 + a]));
      e_scale = std::max(e_scale, std::abs(meta["scales"]["codebook"][scales[j * 4 + a]].get<double>() - f.log_scales[i * 3 + a]));
      e_dc = std::max(e_dc, std::abs(meta["sh0"]["codebook"][sh0[j * 4 + a]].get<double>() - f.sh[i * 48 + a]));
    }
    e_alpha = std::max(e_alpha, std::abs(sh0[j * 4 + 3] / 255.0 - 1 / (1 + std::exp(-double(f.opacity_logits[i])))));
  }
  std::printf("SOG max error against the field (%zu Gaussians, %ju bytes): position %.2e  log-scale %.4f  SH DC %.4f  opacity %.4f\n",
              order.size(), static_cast<std::uintmax_t>(fs::file_size(dir / "scene.sog")), e_pos, e_scale, e_dc, e_alpha);
  EXPECT_LE(e_alpha, 0.5 / 255 + 1e-6);
  EXPECT_LE(e_pos, 1e-3);
  // 256 entries over the field's range of values.
  EXPECT_LE(e_scale, 0.05);
  EXPECT_LE(e_dc, 0.05);

  // A per-object file: one object, its id in every texel.
  entries = ReadStoredZip(dir / "object_2.sog");
  EXPECT_EQ(nlohmann::json::parse(entries["meta.json"])["count"], scene.Object(2).count());
  const auto ids2 = DecodeWebp(entries["ids.webp"], &width, &height);
  for (std::size_t j = 0; j < scene.Object(2).count(); ++j) ASSERT_EQ(ids2[j * 4], 2);
  fs::remove_all(dir);
}

TEST(SogExport, NonFiniteInputIsRefusedAndNothingIsWritten) {
  const fs::path dir = testing::FreshDir("sog_bad");
  sdk::GaussianField f = testing::TestScene(100).field();
  f.log_scales[4] = INFINITY;
  try {
    WriteSog(dir / "bad.sog", f, std::vector<std::uint32_t>{0, 1, 2});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.sog: a Gaussian scale or colour is not finite"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ccgs::exporters
