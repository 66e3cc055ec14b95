#include "exporters/sog/sog_exporter.h"

#include <webp/encode.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/timer.h"

namespace ccgs::exporters {
namespace {
using nlohmann::json;

std::atomic<std::int64_t> webp_nanoseconds{0};

// One texel per Gaussian, RGBA.
struct Texture {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;
  Texture(int w, int h) : width(w), height(h), rgba(static_cast<std::size_t>(w) * h * 4, 0) {}
  std::uint8_t* texel(std::size_t i) { return rgba.data() + i * 4; }
};

std::string EncodeWebp(const Texture& t, const std::filesystem::path& path, const char* name) {
  const core::Timer timer;
  WebPConfig config;
  CCGS_CHECK(WebPConfigInit(&config) && WebPConfigLosslessPreset(&config, 0), "libwebp: bad configuration");
  config.exact = 1;  // keep the colour bytes of texels whose alpha is 0: they are data, not colour
  WebPPicture picture;
  CCGS_CHECK(WebPPictureInit(&picture), "libwebp: version mismatch");
  picture.use_argb = 1;
  picture.width = t.width;
  picture.height = t.height;
  WebPMemoryWriter writer;
  WebPMemoryWriterInit(&writer);
  picture.writer = WebPMemoryWrite;
  picture.custom_ptr = &writer;
  const bool ok = WebPPictureImportRGBA(&picture, t.rgba.data(), t.width * 4) && WebPEncode(&config, &picture);
  const int error = picture.error_code;
  WebPPictureFree(&picture);
  std::string bytes(reinterpret_cast<const char*>(writer.mem), writer.size);
  WebPMemoryWriterClear(&writer);
  CCGS_CHECK(ok, path.string() << ": WebP encoding of " << name << " failed (libwebp error " << error << ")");
  webp_nanoseconds += static_cast<std::int64_t>(timer.Seconds() * 1e9);
  return bytes;
}

// A 256-entry codebook of `values` by 1-D k-means (Lloyd's iterations on a fine histogram,
// started at the quantiles), and each value's nearest entry.
struct Codebook {
  std::vector<float> centroids;      // ascending
  std::vector<std::uint8_t> labels;  // per value
};

Codebook KMeans1d(const std::vector<float>& values) {
  constexpr int kEntries = 256, kBins = 1 << 14;
  Codebook out;
  const auto [lo_it, hi_it] = std::minmax_element(values.begin(), values.end());
  const double lo = *lo_it, hi = *hi_it, width = (hi - lo) / kBins;
  if (!(width > 0)) {
    out.centroids.assign(kEntries, static_cast<float>(lo));
    out.labels.assign(values.size(), 0);
    return out;
  }
  std::vector<double> count(kBins, 0), sum(kBins, 0);
  for (const float v : values) {
    const int b = std::min(kBins - 1, static_cast<int>((v - lo) / width));
    count[b] += 1;
    sum[b] += v;
  }
  std::vector<double> c(kEntries);
  {
    double seen = 0;
    int b = 0;
    for (int k = 0; k < kEntries; ++k) {
      const double target = (k + 0.5) / kEntries * static_cast<double>(values.size());
      while (b < kBins - 1 && seen + count[b] < target) seen += count[b++];
      c[k] = count[b] > 0 ? sum[b] / count[b] : lo + (b + 0.5) * width;
    }
  }
  for (int iteration = 0; iteration < 20; ++iteration) {
    std::sort(c.begin(), c.end());
    std::vector<double> n(kEntries, 0), s(kEntries, 0);
    int k = 0;
    for (int b = 0; b < kBins; ++b) {
      if (count[b] == 0) continue;
      const double x = sum[b] / count[b];
      while (k + 1 < kEntries && std::abs(c[k + 1] - x) <= std::abs(c[k] - x)) ++k;
      n[k] += count[b];
      s[k] += sum[b];
    }
    for (int e = 0; e < kEntries; ++e) {
      if (n[e] > 0) c[e] = s[e] / n[e];
    }
  }
  std::sort(c.begin(), c.end());
  out.centroids.assign(c.begin(), c.end());
  std::vector<float> middles(kEntries - 1);
  for (int e = 0; e + 1 < kEntries; ++e) middles[e] = static_cast<float>(0.5 * (c[e] + c[e + 1]));
  out.labels.resize(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    out.labels[i] = static_cast<std::uint8_t>(std::upper_bound(middles.begin(), middles.end(), values[i]) - middles.begin());
  }
  return out;
}

float LogTransform(float x) { return std::copysign(std::log1p(std::abs(x)), x); }

// A zip of stored (uncompressed) entries, as the .sog bundle is.
void WriteZip(std::ostream& out, const std::vector<std::pair<std::string, std::string>>& entries,
              const std::filesystem::path& path) {
  auto put16 = [&](std::uint32_t v) { out.put(static_cast<char>(v & 0xff)).put(static_cast<char>(v >> 8 & 0xff)); };
  auto put32 = [&](std::uint32_t v) { put16(v & 0xffff), put16(v >> 16); };
  std::vector<std::uint32_t> offsets, crcs;
  std::uint64_t offset = 0;
  for (const auto& [name, bytes] : entries) {
    CCGS_CHECK_INPUT(bytes.size() < 0xFFFFFFFFull && offset < 0xFFFFFFFFull,
                     path.string() << ": " << name << " passes the 4 GiB limit of a zip without zip64");
    const auto crc = static_cast<std::uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
    offsets.push_back(static_cast<std::uint32_t>(offset));
    crcs.push_back(crc);
    put32(0x04034b50), put16(20), put16(0), put16(0), put16(0), put16(0x21);  // 1980-01-01
    put32(crc), put32(static_cast<std::uint32_t>(bytes.size())), put32(static_cast<std::uint32_t>(bytes.size()));
    put16(static_cast<std::uint32_t>(name.size())), put16(0);
    out << name;
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    offset += 30 + name.size() + bytes.size();
  }
  const std::uint64_t directory = offset;
  for (std::size_t e = 0; e < entries.size(); ++e) {
    const auto& [name, bytes] = entries[e];
    put32(0x02014b50), put16(20), put16(20), put16(0), put16(0), put16(0), put16(0x21);
    put32(crcs[e]), put32(static_cast<std::uint32_t>(bytes.size())), put32(static_cast<std::uint32_t>(bytes.size()));
    put16(static_cast<std::uint32_t>(name.size())), put16(0), put16(0), put16(0), put16(0), put32(0), put32(offsets[e]);
    out << name;
    offset += 46 + name.size();
  }
  put32(0x06054b50), put16(0), put16(0), put16(static_cast<std::uint32_t>(entries.size())),
      put16(static_cast<std::uint32_t>(entries.size()));
  put32(static_cast<std::uint32_t>(offset - directory)), put32(static_cast<std::uint32_t>(directory)), put16(0);
}

class SogExporter : public Exporter {
 public:
  std::string name() const override { return "sog"; }
  std::string description() const override { return "SOG (PlayCanvas WebP splats, SH band 0), grouped by object, with ids"; }
  std::vector<std::string> extensions() const override { return {"sog"}; }

  std::vector<ExportedFile> Export(const scene::SceneGraph& scene, const ExportOptions& options) const override {
    return ExportGroupedByObject(scene, options, name(), "sog", WriteSog);
  }
};

}  // namespace

double SogWebpSeconds() { return static_cast<double>(webp_nanoseconds.load()) * 1e-9; }

void WriteSog(const std::filesystem::path& path, const sdk::GaussianField& f, std::span<const std::uint32_t> idx) {
  const std::size_t n = idx.size(), sh_per = static_cast<std::size_t>(f.sh_coefficients()) * 3;
  CCGS_CHECK_INPUT(n > 0, path.string() << ": no Gaussians to write");
  const int width = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n)) / 4) * 4);
  const int height = static_cast<int>(std::ceil(static_cast<double>(n) / width / 4) * 4);

  // Positions: 16 bits per axis between the log-transformed bounds.
  std::array<float, 3> mins = {INFINITY, INFINITY, INFINITY}, maxs = {-INFINITY, -INFINITY, -INFINITY};
  for (const std::uint32_t i : idx) {
    for (int a = 0; a < 3; ++a) {
      const float v = LogTransform(f.means[i * 3 + a]);
      CCGS_CHECK_INPUT(std::isfinite(v), path.string() << ": a Gaussian position is not finite");
      mins[a] = std::min(mins[a], v);
      maxs[a] = std::max(maxs[a], v);
    }
  }
  Texture means_l(width, height), means_u(width, height), quats(width, height), scales(width, height),
      sh0(width, height), ids(width, height);
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t i = idx[j];
    std::uint8_t* lo = means_l.texel(j);
    std::uint8_t* hi = means_u.texel(j);
    for (int a = 0; a < 3; ++a) {
      const float range = maxs[a] - mins[a];
      const float t = range > 0 ? (LogTransform(f.means[i * 3 + a]) - mins[a]) / range : 0.0f;
      const auto q = static_cast<std::uint32_t>(std::lround(std::clamp(t, 0.0f, 1.0f) * 65535.0f));
      lo[a] = static_cast<std::uint8_t>(q & 0xff);
      hi[a] = static_cast<std::uint8_t>(q >> 8);
    }
    lo[3] = hi[3] = 255;
    // Rotation: unit (w, x, y, z), largest component made positive and left out.
    const float* r = &f.rotations[i * 4];
    float q[4] = {r[0], r[1], r[2], r[3]};
    const float norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(norm > 0)) q[0] = 1, q[1] = q[2] = q[3] = 0;
    else for (float& v : q) v /= norm;
    int largest = 0;
    for (int c = 1; c < 4; ++c) {
      if (std::abs(q[c]) > std::abs(q[largest])) largest = c;
    }
    const float sign = q[largest] < 0 ? -1.0f : 1.0f;
    std::uint8_t* t = quats.texel(j);
    for (int c = 0, o = 0; c < 4; ++c) {
      if (c == largest) continue;
      // Components of a unit quaternion other than the largest lie in [-sqrt(1/2), sqrt(1/2)].
      t[o++] = static_cast<std::uint8_t>(std::lround(255.0f * std::clamp(sign * q[c] * 0.70710678f + 0.5f, 0.0f, 1.0f)));
    }
    t[3] = static_cast<std::uint8_t>(252 + largest);
    std::uint8_t* id = ids.texel(j);
    const auto label = static_cast<std::uint32_t>(f.labels[i]);
    id[0] = label & 0xff, id[1] = label >> 8 & 0xff, id[2] = label >> 16 & 0xff, id[3] = 255;
  }
  CCGS_CHECK_INPUT(std::all_of(idx.begin(), idx.end(), [&](std::uint32_t i) { return f.labels[i] < (1 << 24); }),
                   path.string() << ": object ids must be below 2^24 for SOG's id texture");

  std::vector<float> log_scales(n * 3), dc(n * 3);
  for (std::size_t j = 0; j < n; ++j) {
    for (int a = 0; a < 3; ++a) {
      log_scales[j * 3 + a] = f.log_scales[idx[j] * 3 + a];
      dc[j * 3 + a] = f.sh[idx[j] * sh_per + a];
    }
  }
  CCGS_CHECK_INPUT(std::all_of(log_scales.begin(), log_scales.end(), [](float v) { return std::isfinite(v); }) &&
                       std::all_of(dc.begin(), dc.end(), [](float v) { return std::isfinite(v); }),
                   path.string() << ": a Gaussian scale or colour is not finite");
  const Codebook scale_book = KMeans1d(log_scales), dc_book = KMeans1d(dc);
  for (std::size_t j = 0; j < n; ++j) {
    std::uint8_t* s = scales.texel(j);
    std::uint8_t* c = sh0.texel(j);
    for (int a = 0; a < 3; ++a) {
      s[a] = scale_book.labels[j * 3 + a];
      c[a] = dc_book.labels[j * 3 + a];
    }
    s[3] = 255;
    c[3] = static_cast<std::uint8_t>(std::lround(std::clamp(Sigmoid(f.opacity_logits[idx[j]]), 0.0f, 1.0f) * 255.0f));
  }

  const json meta = {{"version", 2},
                     {"asset", {{"generator", "ccgs"}}},
                     {"count", n},
                     {"means", {{"mins", mins}, {"maxs", maxs}, {"files", {"means_l.webp", "means_u.webp"}}}},
                     {"scales", {{"codebook", scale_book.centroids}, {"files", {"scales.webp"}}}},
                     {"quats", {{"files", {"quats.webp"}}}},
                     {"sh0", {{"codebook", dc_book.centroids}, {"files", {"sh0.webp"}}}},
                     {"ccgs", {{"objectIds", {{"files", {"ids.webp"}}, {"encoding", "r | g << 8 | b << 16"}}}}}};
  std::vector<std::pair<std::string, std::string>> entries = {{"meta.json", meta.dump()}};
  const std::pair<const char*, const Texture*> images[] = {{"means_l.webp", &means_l}, {"means_u.webp", &means_u},
                                                           {"quats.webp", &quats},     {"scales.webp", &scales},
                                                           {"sh0.webp", &sh0},         {"ids.webp", &ids}};
  for (const auto& [name, texture] : images) entries.emplace_back(name, EncodeWebp(*texture, path, name));
  core::WriteStreamAtomically(path, [&](std::ostream& out) { WriteZip(out, entries, path); });
}

std::unique_ptr<Exporter> MakeSogExporter() { return std::make_unique<SogExporter>(); }

}  // namespace ccgs::exporters
