#include "exporters/spz/spz_exporter.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>

#include "exporters/common/frame.h"
#include "framework/core/atomic_file.h"
#include "framework/core/check.h"

namespace ccgs::exporters {
namespace {

constexpr std::uint32_t kMagic = 0x5053474e;  // "NGSP"
constexpr std::uint32_t kVersion = 3;
constexpr float kColourScale = 0.15f;

std::uint8_t ToByte(float x) { return static_cast<std::uint8_t>(std::clamp(std::round(x), 0.0f, 255.0f)); }

// round(128 x) + 128, snapped to the centre of a bucket of `bucket` values (0 stays exact).
std::uint8_t QuantiseSh(float x, int bucket) {
  int q = static_cast<int>(std::round(x * 128.0f) + 128.0f);
  q = (q + bucket / 2) / bucket * bucket;
  return static_cast<std::uint8_t>(std::clamp(q, 0, 255));
}

// Unit (x, y, z, w): the index of the largest |component| and the other three as sign + 9 bits.
void PackRotation(const float* q, std::uint8_t* out) {
  int largest = 0;
  for (int i = 1; i < 4; ++i) {
    if (std::abs(q[i]) > std::abs(q[largest])) largest = i;
  }
  const bool negate = q[largest] < 0;  // q and -q are the same rotation: make the largest positive
  std::uint32_t packed = static_cast<std::uint32_t>(largest);
  for (int i = 0; i < 4; ++i) {
    if (i == largest) continue;
    const std::uint32_t sign = (q[i] < 0) != negate;
    const auto magnitude = static_cast<std::uint32_t>(511.0f * (std::abs(q[i]) / 0.70710678f) + 0.5f);
    packed = packed << 10 | sign << 9 | std::min<std::uint32_t>(magnitude, 511);
  }
  for (int b = 0; b < 4; ++b) out[b] = static_cast<std::uint8_t>(packed >> (8 * b));
}

// A gzip stream onto an ostream, fed in pieces.
class GzipWriter {
 public:
  explicit GzipWriter(std::ostream& out, const std::filesystem::path& path) : out_(out), path_(path) {
    // Run-length matching only (Z_RLE): on the quantised, attribute-major bytes it is both faster
    // and smaller than the default strategy (1M Gaussians, bench_export: 1.1 s and 30.3 MB against
    // 1.9 s and 34.3 MB at level 1). Any gzip reader inflates it.
    CCGS_CHECK(deflateInit2(&z_, 1, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_RLE) == Z_OK,
               path_.string() << ": zlib could not start");
  }
  ~GzipWriter() { deflateEnd(&z_); }
  void Write(const void* data, std::size_t n) { Run(data, n, Z_NO_FLUSH); }
  void Finish() { Run(nullptr, 0, Z_FINISH); }

 private:
  void Run(const void* data, std::size_t n, int flush) {
    z_.next_in = static_cast<Bytef*>(const_cast<void*>(data));
    z_.avail_in = static_cast<uInt>(n);
    int result;
    do {
      z_.next_out = buffer_;
      z_.avail_out = sizeof(buffer_);
      result = deflate(&z_, flush);
      CCGS_CHECK(result != Z_STREAM_ERROR, path_.string() << ": zlib failed");
      out_.write(reinterpret_cast<const char*>(buffer_), static_cast<std::streamsize>(sizeof(buffer_) - z_.avail_out));
    } while (z_.avail_out == 0 || (flush == Z_FINISH && result != Z_STREAM_END));
  }
  std::ostream& out_;
  std::filesystem::path path_;
  z_stream z_{};
  Bytef buffer_[1 << 16];
};

class SpzExporter : public Exporter {
 public:
  std::string name() const override { return "spz"; }
  std::string description() const override { return "SPZ compressed splats (Niantic, v3), grouped by object"; }
  std::vector<std::string> extensions() const override { return {"spz"}; }

  std::vector<ExportedFile> Export(const scene::SceneGraph& scene, const ExportOptions& options) const override {
    const scene::UpAxis up = scene.up();
    return ExportGroupedByObject(scene, options, name(), "spz",
                                 [&up](const std::filesystem::path& path, const sdk::GaussianField& field,
                                       std::span<const std::uint32_t> indices) { WriteSpz(path, field, indices, up); });
  }
};

}  // namespace

void WriteSpz(const std::filesystem::path& path, const sdk::GaussianField& f, std::span<const std::uint32_t> idx,
              const scene::UpAxis& up) {
  CCGS_CHECK_INPUT(!idx.empty(), path.string() << ": no Gaussians to write");
  CCGS_CHECK_INPUT(f.sh_degree >= 0 && f.sh_degree <= 3, path.string() << ": SH degree " << f.sh_degree
                                                                       << " cannot be written to SPZ (0..3)");
  const ExportFrame frame(up, f.sh_degree);
  const std::size_t n = idx.size(), sh_per = static_cast<std::size_t>(f.sh_coefficients()) * 3;
  const int rest = f.sh_coefficients() - 1;  // coefficients after the DC term

  // Fixed point: 12 fractional bits (1/4096 units) unless the scene needs a wider range.
  float extent = 0;
  for (const std::uint32_t i : idx) {
    for (int a = 0; a < 3; ++a) {
      const float v = f.means[i * 3 + a];
      CCGS_CHECK_INPUT(std::isfinite(v), path.string() << ": a Gaussian position is not finite (Gaussian " << i << ")");
      extent = std::max(extent, std::abs(v));
    }
  }
  int fractional_bits = 12;
  while (fractional_bits > 0 && extent * static_cast<float>(1 << fractional_bits) >= 8388607.0f) --fractional_bits;
  CCGS_CHECK_INPUT(extent < 8388607.0f, path.string() << ": positions up to " << extent << " exceed SPZ's range");
  const float fixed_scale = static_cast<float>(1 << fractional_bits);

  core::WriteStreamAtomically(path, [&](std::ostream& out) {
    GzipWriter gz(out, path);
    std::uint8_t header[16] = {};
    const std::uint32_t fields[3] = {kMagic, kVersion, static_cast<std::uint32_t>(n)};
    std::memcpy(header, fields, 12);
    header[12] = static_cast<std::uint8_t>(f.sh_degree);
    header[13] = static_cast<std::uint8_t>(fractional_bits);
    gz.Write(header, sizeof(header));

    // One attribute at a time (the format is attribute-major), in chunks of Gaussians.
    constexpr std::size_t kChunk = 1 << 14;
    std::vector<std::uint8_t> bytes(kChunk * std::max<std::size_t>(9, rest * 3));
    auto each_chunk = [&](std::size_t per_gaussian, const std::function<void(std::size_t, std::uint8_t*)>& encode) {
      for (std::size_t begin = 0; begin < n; begin += kChunk) {
        const std::size_t m = std::min(kChunk, n - begin);
        for (std::size_t j = 0; j < m; ++j) encode(idx[begin + j], bytes.data() + j * per_gaussian);
        gz.Write(bytes.data(), m * per_gaussian);
      }
    };
    each_chunk(9, [&](std::size_t i, std::uint8_t* o) {
      float p[3];
      frame.Position(&f.means[i * 3], p);
      for (int a = 0; a < 3; ++a) {
        const auto v = static_cast<std::int32_t>(std::round(p[a] * fixed_scale));
        o[a * 3 + 0] = static_cast<std::uint8_t>(v & 0xff);
        o[a * 3 + 1] = static_cast<std::uint8_t>((v >> 8) & 0xff);
        o[a * 3 + 2] = static_cast<std::uint8_t>((v >> 16) & 0xff);
      }
    });
    each_chunk(1, [&](std::size_t i, std::uint8_t* o) { o[0] = ToByte(Sigmoid(f.opacity_logits[i]) * 255.0f); });
    each_chunk(3, [&](std::size_t i, std::uint8_t* o) {
      for (int c = 0; c < 3; ++c) o[c] = ToByte(f.sh[i * sh_per + c] * (kColourScale * 255.0f) + 0.5f * 255.0f);
    });
    each_chunk(3, [&](std::size_t i, std::uint8_t* o) {
      for (int a = 0; a < 3; ++a) o[a] = ToByte((f.log_scales[i * 3 + a] + 10.0f) * 16.0f);
    });
    each_chunk(4, [&](std::size_t i, std::uint8_t* o) {
      float q[4];
      frame.Rotation(&f.rotations[i * 4], q);
      PackRotation(q, o);
    });
    if (rest > 0) {
      std::vector<float> sh(sh_per);
      each_chunk(static_cast<std::size_t>(rest) * 3, [&](std::size_t i, std::uint8_t* o) {
        frame.Sh(&f.sh[i * sh_per], f.sh_coefficients(), sh.data());
        for (int k = 0; k < rest; ++k) {
          for (int c = 0; c < 3; ++c) o[k * 3 + c] = QuantiseSh(sh[(k + 1) * 3 + c], k < 3 ? 8 : 16);
        }
      });
    }
    gz.Finish();
  });
}

std::unique_ptr<Exporter> MakeSpzExporter() { return std::make_unique<SpzExporter>(); }

}  // namespace ccgs::exporters
