#include "exporters/pointcloud/pointcloud_exporter.h"

#include <cstring>
#include <functional>
#include <sstream>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/io/ply.h"
#include "framework/scene/ply_stream.h"

namespace ccgs::exporters {
namespace {

using CloudWriter =
    std::function<void(const std::filesystem::path&, const sdk::GaussianField&, std::span<const std::uint32_t>)>;

// One point: centre, diffuse colour, label.
struct Point {
  const float* xyz;
  std::array<std::uint8_t, 3> rgb;
  sdk::label_t label;
};

Point PointOf(const sdk::GaussianField& f, std::size_t i, std::size_t sh_per) {
  return {&f.means[i * 3], DcToRgb8(&f.sh[i * sh_per]), f.labels[i]};
}

// PCD rows: point(i) gives row i. The colour field is PCL's `rgb` (its PointXYZRGB convention: the
// bytes b, g, r, a of one 4-byte float field, a = 255), the name three.js's PCDLoader and
// loaders.gl read (PCL reads rgb and rgba alike); the label is uint32 as in PointXYZRGBL.
void WritePcdRows(const std::filesystem::path& path, std::size_t n, const std::function<Point(std::size_t)>& point) {
  core::WriteStreamAtomically(path, [&](std::ostream& out) {
    out << "# .PCD v0.7 - Point Cloud Data file format\n"
           "VERSION 0.7\n"
           "FIELDS x y z rgb label\n"
           "SIZE 4 4 4 4 4\n"
           "TYPE F F F F U\n"
           "COUNT 1 1 1 1 1\n"
        << "WIDTH " << n << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n << "\nDATA binary\n";
    constexpr std::size_t kChunk = 1 << 14, kStride = 20;
    std::vector<char> buffer(kChunk * kStride);
    for (std::size_t begin = 0; begin < n; begin += kChunk) {
      const std::size_t m = std::min(kChunk, n - begin);
      for (std::size_t j = 0; j < m; ++j) {
        const Point p = point(begin + j);
        char* dst = buffer.data() + j * kStride;
        std::memcpy(dst, p.xyz, 12);
        const std::uint32_t rgba = 0xFF000000u | std::uint32_t{p.rgb[0]} << 16 | std::uint32_t{p.rgb[1]} << 8 | p.rgb[2];  // little-endian: b g r a
        const std::uint32_t label = static_cast<std::uint32_t>(p.label);
        std::memcpy(dst + 12, &rgba, 4);
        std::memcpy(dst + 16, &label, 4);
      }
      out.write(buffer.data(), static_cast<std::streamsize>(m * kStride));
    }
  });
}

void WriteCentresPcd(const std::filesystem::path& path, const sdk::GaussianField& f, std::span<const std::uint32_t> idx) {
  const std::size_t sh_per = static_cast<std::size_t>(f.sh_coefficients()) * 3;
  WritePcdRows(path, idx.size(), [&](std::size_t j) { return PointOf(f, idx[j], sh_per); });
}

// Same columns as io::WriteSegmentedPointCloudPly, streamed from the field.
void WriteCentresPly(const std::filesystem::path& path, const sdk::GaussianField& f, std::span<const std::uint32_t> idx) {
  const std::size_t sh_per = static_cast<std::size_t>(f.sh_coefficients()) * 3;
  const std::vector<scene::PlyColumn> columns = {{"x"},
                                                 {"y"},
                                                 {"z"},
                                                 {"red", io::PlyType::kUint8},
                                                 {"green", io::PlyType::kUint8},
                                                 {"blue", io::PlyType::kUint8},
                                                 {"label", io::PlyType::kInt32},
                                                 {"scalar_label", io::PlyType::kInt32}};
  scene::WritePlyRows(path, {"labelled point cloud: label 0 = no object; scalar_label repeats it for CloudCompare"},
                      "vertex", columns, idx.size(), [&](std::size_t begin, std::size_t end, char* out) {
                        for (std::size_t j = begin; j < end; ++j, out += 23) {
                          const Point p = PointOf(f, idx[j], sh_per);
                          std::memcpy(out, p.xyz, 12);
                          std::memcpy(out + 12, p.rgb.data(), 3);
                          std::memcpy(out + 15, &p.label, 4);
                          std::memcpy(out + 19, &p.label, 4);
                        }
                      });
}

class PointCloudExporter : public Exporter {
 public:
  PointCloudExporter(std::string name, std::string description, std::string extension, std::string suffix,
                     CloudWriter write)
      : name_(std::move(name)), description_(std::move(description)), extension_(std::move(extension)),
        suffix_(std::move(suffix)), write_(std::move(write)) {}

  std::string name() const override { return name_; }
  std::string description() const override { return description_; }
  std::vector<std::string> extensions() const override { return {extension_}; }

  std::vector<ExportedFile> Export(const scene::SceneGraph& scene, const ExportOptions& options) const override {
    std::vector<ExportedFile> files;
    const auto scene_path = options.out_dir / (options.scene_name + suffix_ + "." + extension_);
    write_(scene_path, scene.field(), SceneIndices(scene, options));
    files.push_back({name_, scene_path, sdk::kNoObject, true});
    if (options.per_object) {
      const auto objects = ForEachObject(scene, [&](const scene::ObjectNode& node) {
        const auto path = options.out_dir / (ObjectStem(node.id) + suffix_ + "." + extension_);
        write_(path, scene.field(), node.gaussians);
        return ExportedFile{name_, path, node.id, false};
      });
      files.insert(files.end(), objects.begin(), objects.end());
    }
    return files;
  }

 private:
  std::string name_, description_, extension_, suffix_;
  CloudWriter write_;
};

}  // namespace

sdk::SegmentedPointCloud CentresAsPointCloud(const sdk::GaussianField& field, std::span<const std::uint32_t> indices) {
  sdk::SegmentedPointCloud cloud;
  const std::size_t n = indices.size(), sh_per = static_cast<std::size_t>(field.sh_coefficients()) * 3;
  cloud.xyz.resize(n * 3);
  cloud.rgb.resize(n * 3);
  cloud.labels.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t i = indices[j];
    std::memcpy(&cloud.xyz[j * 3], &field.means[i * 3], 3 * sizeof(float));
    const auto rgb = DcToRgb8(&field.sh[i * sh_per]);
    std::memcpy(&cloud.rgb[j * 3], rgb.data(), 3);
    cloud.labels[j] = field.labels[i];
  }
  return cloud;
}

void WriteLabelledPcd(const std::filesystem::path& path, const sdk::SegmentedPointCloud& cloud) {
  const std::size_t n = cloud.size();
  CCGS_CHECK(cloud.xyz.size() == n * 3 && (cloud.rgb.empty() || cloud.rgb.size() == n * 3),
             path.string() << ": point cloud arrays disagree");
  WritePcdRows(path, n, [&](std::size_t i) {
    Point p{&cloud.xyz[i * 3], {255, 255, 255}, cloud.labels[i]};
    if (!cloud.rgb.empty()) p.rgb = {cloud.rgb[i * 3], cloud.rgb[i * 3 + 1], cloud.rgb[i * 3 + 2]};
    return p;
  });
}

std::unique_ptr<Exporter> MakeCloudPlyExporter() {
  return std::make_unique<PointCloudExporter>("cloud", "labelled point cloud PLY (xyz, rgb, int label + scalar_label)", "ply",
                                              "_points", WriteCentresPly);
}

std::unique_ptr<Exporter> MakePcdExporter() {
  return std::make_unique<PointCloudExporter>("pcd", "labelled point cloud PCD (x y z rgb label, binary)", "pcd", "",
                                              WriteCentresPcd);
}

}  // namespace ccgs::exporters
