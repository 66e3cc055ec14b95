#include "framework/io/dataset.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string_view>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "framework/io/dataset_internal.h"
#include "framework/io/image_io.h"
#include "framework/io/instance_ground_truth.h"
#include "framework/io/input_file.h"
#include "framework/io/ply.h"
#include "framework/io/scannet_instances.h"
#include "framework/io/undistort.h"

namespace ccgs::io {
namespace fs = std::filesystem;

void DatasetOptions::Check() const {
  CCGS_CHECK_INPUT(!path.empty(), "dataset path is empty");
  CCGS_CHECK_INPUT(stride >= 1, "dataset stride must be at least 1, got " << stride);
  CCGS_CHECK_INPUT(max_frames >= 0, "dataset max_frames must be 0 (all) or positive, got " << max_frames);
  CCGS_CHECK_INPUT(width >= 0 && height >= 0, "dataset working size " << width << "x" << height
                                                                        << " must not be negative");
  CCGS_CHECK_INPUT((width == 0) == (height == 0), "dataset working size needs both width and height (got "
                                                      << width << "x" << height << "); 0x0 keeps the native size");
  CCGS_CHECK_INPUT(width == 0 || (width >= kMinFrameSide && height >= kMinFrameSide),
                   "dataset working size " << width << "x" << height << " is below the smallest frame of "
                                           << kMinFrameSide << "x" << kMinFrameSide << " pixels");
  CCGS_CHECK_INPUT(test_every >= 0 && test_every != 1,
                   "dataset test_every must be 0 (no test frames) or at least 2, got " << test_every);
}

namespace internal {

std::vector<NumberedFile> ListNumbered(const fs::path& dir, const std::string& prefix,
                                       const std::vector<std::string>& extensions) {
  std::vector<NumberedFile> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    for (const std::string& ext : extensions) {
      // Extensions in any case: cameras and some operating systems write rgb_3.PNG or IMG_1.JPG.
      if (name.size() <= prefix.size() + ext.size() || name.compare(0, prefix.size(), prefix) != 0 ||
          !std::equal(ext.begin(), ext.end(), name.end() - static_cast<std::ptrdiff_t>(ext.size()),
                      [](char a, char b) { return std::tolower(static_cast<unsigned char>(a)) ==
                                                  std::tolower(static_cast<unsigned char>(b)); })) {
        continue;
      }
      const std::string middle = name.substr(prefix.size(), name.size() - prefix.size() - ext.size());
      if (middle.empty() || !std::all_of(middle.begin(), middle.end(), ::isdigit)) continue;
      // Named like a frame but not a file: an error, not a silently shorter sequence.
      CheckRegularFile(entry.path());
      CCGS_CHECK_INPUT(middle.size() <= 18, entry.path().string() << ": frame number " << middle << " is too large");
      out.push_back({std::stoll(middle), entry.path()});
    }
  }
  CCGS_CHECK_INPUT(!ec, dir.string() << ": cannot list folder: " << ec.message());
  std::sort(out.begin(), out.end(), [](const NumberedFile& a, const NumberedFile& b) {
    return a.number != b.number ? a.number < b.number : a.path < b.path;
  });
  // rgb_1.png and rgb_01.png are one frame number twice: which image the frame is would be a
  // guess, and the sequence would have one frame more than its poses.
  for (std::size_t i = 1; i < out.size(); ++i) {
    CCGS_CHECK_INPUT(out[i].number != out[i - 1].number,
                     out[i - 1].path.string() << " and " << out[i].path.filename().string() << " are both frame "
                                              << out[i].number << "; keep one");
  }
  return out;
}

std::string ReadTextFile(const fs::path& path) {
  std::error_code ec;
  CCGS_CHECK_INPUT(fs::is_regular_file(path, ec), path.string() << ": file not found");
  std::ifstream in(path);
  CCGS_CHECK_INPUT(in, path.string() << ": cannot open for reading");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::array<double, 16> ParseMatrix4(const std::string& text, const std::string& where) {
  std::istringstream in(text);
  std::array<double, 16> m{};
  int count = 0;
  std::string token;
  while (in >> token) {
    double v = 0;
    try {
      std::size_t used = 0;
      v = std::stod(token, &used);
      CCGS_CHECK_INPUT(used == token.size(), where << ": '" << token << "' is not a number");
    } catch (const std::invalid_argument&) {
      // "inf"/"nan" are parsed by stod; anything else is not a number.
      CCGS_CHECK_INPUT(false, where << ": '" << token << "' is not a number");
    } catch (const std::out_of_range&) {
      v = std::numeric_limits<double>::infinity();
    }
    if (count < 16) m[count] = v;
    ++count;
  }
  CCGS_CHECK_INPUT(count == 16, where << ": expected 16 values (a 4x4 matrix), found " << count);
  return m;
}

std::array<double, 16> ReadMatrix4File(const fs::path& path) {
  return ParseMatrix4(ReadTextFile(path), path.string());
}

bool AllFinite(const std::array<double, 16>& m) {
  return std::all_of(m.begin(), m.end(), [](double v) { return std::isfinite(v); });
}

void CheckRigid(const std::array<double, 16>& m, const std::string& where) {
  CCGS_CHECK_INPUT(std::abs(m[12]) < 1e-6 && std::abs(m[13]) < 1e-6 && std::abs(m[14]) < 1e-6 &&
                       std::abs(m[15] - 1) < 1e-6,
                   where << ": last row of the pose must be 0 0 0 1");
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      double dot = 0;
      for (int k = 0; k < 3; ++k) dot += m[k * 4 + a] * m[k * 4 + b];
      CCGS_CHECK_INPUT(std::abs(dot - (a == b ? 1.0 : 0.0)) < 1e-3,
                       where << ": the pose's rotation part is not orthonormal");
    }
  }
  const double det = m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) +
                     m[2] * (m[4] * m[9] - m[5] * m[8]);
  CCGS_CHECK_INPUT(det > 0, where << ": the pose's rotation part has determinant " << det
                                  << " (a reflection, not a rotation; it must be +1)");
}

}  // namespace internal

// ---------------------------------------------------------------------------------------------

Dataset::Dataset(Contents contents, const DatasetOptions& options)
    : contents_(std::move(contents)), options_(options) {
  options_.Check();
  const int total = static_cast<int>(contents_.files.size());
  CCGS_CHECK(contents_.cameras.size() == contents_.files.size(), "dataset reader gave mismatched arrays");
  CCGS_CHECK(contents_.undistorters.empty() || contents_.undistorters.size() == contents_.files.size(),
             "dataset reader gave mismatched undistorters");
  CCGS_CHECK_INPUT(total > 0, contents_.path << ": the dataset holds no frames");
  if (!options_.instance_ground_truth.empty()) {
    CheckRegularFile(options_.instance_ground_truth);
    contents_.point_cloud_path = options_.instance_ground_truth;
    contents_.scannet_segments_path.clear();
    contents_.scannet_aggregation_path.clear();
  }
  for (int i = 0; i < total; i += options_.stride) {
    if (options_.max_frames > 0 && static_cast<int>(selected_.size()) >= options_.max_frames) break;
    selected_.push_back(i);
  }
  const sdk::Camera& first = contents_.cameras[static_cast<std::size_t>(selected_.front())];
  const std::string& first_image = contents_.files[static_cast<std::size_t>(selected_.front())].rgb;
  CCGS_CHECK_INPUT(first.width >= kMinFrameSide && first.height >= kMinFrameSide,
                   first_image << ": the frames are " << first.width << "x" << first.height
                               << " pixels; a frame must be at least " << kMinFrameSide << "x" << kMinFrameSide);
  const std::string& cameras_file = contents_.cameras_file.empty() ? contents_.path : contents_.cameras_file;
  for (const int k : selected_) {
    const sdk::Camera& camera = contents_.cameras[static_cast<std::size_t>(k)];
    const bool focal_ok = std::isfinite(camera.fx) && std::isfinite(camera.fy) && camera.fx > 0 && camera.fy > 0;
    const bool centre_ok = std::isfinite(camera.cx) && std::isfinite(camera.cy);
    CCGS_CHECK_INPUT(focal_ok && centre_ok, cameras_file << ": the camera of frame '"
                                                         << contents_.files[static_cast<std::size_t>(k)].name
                                                         << "' has fx " << camera.fx << ", fy " << camera.fy
                                                         << ", cx " << camera.cx << ", cy " << camera.cy
                                                         << " (focal lengths must be positive and finite)");
  }
  native_width_ = first.width;
  native_height_ = first.height;
  if (!contents_.depth_cameras.empty()) {
    native_depth_width_ = contents_.depth_cameras.front().width;
    native_depth_height_ = contents_.depth_cameras.front().height;
  }
}

void Dataset::WorkingSize(int native_width, int native_height, int* width, int* height) const {
  if (options_.width == 0) {
    *width = native_width;
    *height = native_height;
  } else if (native_width == native_width_ && native_height == native_height_) {
    *width = options_.width;
    *height = options_.height;
  } else {
    // Depth at its own resolution keeps its ratio to the colour image.
    *width = std::max(1, static_cast<int>(std::lround(static_cast<double>(native_width) * options_.width / native_width_)));
    *height = std::max(1, static_cast<int>(std::lround(static_cast<double>(native_height) * options_.height / native_height_)));
  }
}

sdk::Camera Dataset::Scaled(const sdk::Camera& native, int width, int height) const {
  sdk::Camera c = native;
  if (width == native.width && height == native.height) return c;
  // Pixel centres sit at integer coordinates, so the image edge is at -0.5.
  const double sx = static_cast<double>(width) / native.width, sy = static_cast<double>(height) / native.height;
  c.width = width;
  c.height = height;
  c.fx = native.fx * sx;
  c.fy = native.fy * sy;
  c.cx = (native.cx + 0.5) * sx - 0.5;
  c.cy = (native.cy + 0.5) * sy - 0.5;
  return c;
}

sdk::Camera Dataset::CameraAt(int i) const {
  CCGS_CHECK(i >= 0 && i < size(), "frame " << i << " out of range 0.." << size() - 1);
  const sdk::Camera& native = contents_.cameras[static_cast<std::size_t>(selected_[static_cast<std::size_t>(i)])];
  int w = 0, h = 0;
  WorkingSize(native.width, native.height, &w, &h);
  return Scaled(native, w, h);
}

const Undistorter* Dataset::UndistorterOf(std::size_t k) const {
  return contents_.undistorters.empty() ? nullptr : contents_.undistorters[k].get();
}

const FrameFiles& Dataset::FilesAt(int i) const {
  CCGS_CHECK(i >= 0 && i < size(), "frame " << i << " out of range 0.." << size() - 1);
  return contents_.files[static_cast<std::size_t>(selected_[static_cast<std::size_t>(i)])];
}

bool Dataset::IsTestFrame(int i) const { return options_.test_every > 0 && i % options_.test_every == 0; }

std::vector<int> Dataset::FrameIndices(Split split) const {
  std::vector<int> out;
  for (int i = 0; i < size(); ++i) {
    if (split == Split::kAll || (split == Split::kTest) == IsTestFrame(i)) out.push_back(i);
  }
  return out;
}

sdk::Frame Dataset::LoadFrame(int i) const {
  const FrameFiles& files = FilesAt(i);
  const sdk::Camera& native = contents_.cameras[static_cast<std::size_t>(selected_[static_cast<std::size_t>(i)])];
  sdk::Frame frame;
  frame.index = i;
  frame.name = files.name;
  const Undistorter* undistort = UndistorterOf(static_cast<std::size_t>(selected_[static_cast<std::size_t>(i)]));
  sdk::ImageRgb8 rgb = ReadImageRgb8(files.rgb);
  CCGS_CHECK_INPUT(rgb.width == native.width && rgb.height == native.height,
                   files.rgb << ": image is " << rgb.width << "x" << rgb.height << " but its camera says "
                             << native.width << "x" << native.height);
  if (undistort) rgb = undistort->Rgb(rgb);
  frame.camera = CameraAt(i);
  frame.rgb = ResizeRgb(rgb, frame.camera.width, frame.camera.height);
  if (!files.depth.empty() && !contents_.depth_cameras.empty()) {
    const sdk::Camera& depth_native =
        contents_.depth_cameras[static_cast<std::size_t>(selected_[static_cast<std::size_t>(i)])];
    sdk::DepthImage depth = ReadDepthPng(files.depth, contents_.depth_scale);
    if (contents_.depth_may_differ_in_size) {
      CCGS_CHECK_INPUT(depth.width == depth_native.width && depth.height == depth_native.height,
                       files.depth << ": depth image is " << depth.width << "x" << depth.height
                                   << " but the depth camera is " << depth_native.width << "x"
                                   << depth_native.height);
    } else {
      CCGS_CHECK_INPUT(depth.width == rgb.width && depth.height == rgb.height,
                       files.depth << ": depth image is " << depth.width << "x" << depth.height
                                   << " but the colour image " << files.rgb << " is " << rgb.width << "x"
                                   << rgb.height << " (this layout stores both at one resolution)");
    }
    if (undistort) depth = undistort->Depth(depth);
    int w = 0, h = 0;
    WorkingSize(depth.width, depth.height, &w, &h);
    sdk::Camera depth_camera = depth_native;
    depth_camera.width = depth.width;
    depth_camera.height = depth.height;
    depth_camera.cam_to_world = native.cam_to_world;
    frame.depth_camera = Scaled(depth_camera, w, h);
    frame.depth = ResizeDepth(depth, w, h);
  }
  return frame;
}

std::vector<sdk::Frame> Dataset::LoadFrames(Split split) const {
  const std::vector<int> indices = FrameIndices(split);
  std::vector<sdk::Frame> frames(indices.size());
  core::ParallelFor(static_cast<std::int64_t>(indices.size()),
                    [&](std::int64_t k) { frames[static_cast<std::size_t>(k)] = LoadFrame(indices[static_cast<std::size_t>(k)]); });
  return frames;
}

void Dataset::CheckFrameFiles(bool decode) const {
  const auto check = [&](const std::string& path, int width, int height, const char* what) {
    if (path.empty()) return;
    CheckRegularFile(path);
    CCGS_CHECK_INPUT(RegularFileSize(path) > 0, path << ": " << what << " file is empty");
    if (!decode) return;
    // Depth is read as a run reads it, so a depth image of the wrong kind is found here too.
    int w = 0, h = 0;
    if (std::string_view(what) == "depth") {
      const sdk::DepthImage depth = ReadDepthPng(path, contents_.depth_scale);
      w = depth.width, h = depth.height;
    } else {
      const ImageFileInfo info = ReadImageInfo(path);
      w = info.width, h = info.height;
    }
    CCGS_CHECK_INPUT(width <= 0 || (w == width && h == height),
                     path << ": " << what << " image is " << w << "x" << h << " but its camera says " << width << "x"
                          << height);
  };
  for (int i = 0; i < size(); ++i) {
    const std::size_t k = static_cast<std::size_t>(selected_[static_cast<std::size_t>(i)]);
    const FrameFiles& files = contents_.files[k];
    const sdk::Camera& native = contents_.cameras[k];
    check(files.rgb, native.width, native.height, "colour");
    if (!contents_.depth_cameras.empty()) {
      const sdk::Camera& depth = contents_.depth_cameras[k];
      check(files.depth, contents_.depth_may_differ_in_size ? depth.width : native.width,
            contents_.depth_may_differ_in_size ? depth.height : native.height, "depth");
    }
    check(files.instance, native.width, native.height, "instance mask");
    check(files.semantic, native.width, native.height, "semantic class");
  }
}

bool Dataset::HasInstanceMasks() const { return !contents_.files.front().instance.empty(); }
bool Dataset::HasSemanticClasses() const { return !contents_.files.front().semantic.empty(); }

namespace {
// A label image of the dataset as stored (the size of its colour image), checked.
sdk::LabelImage ReadStoredLabels(const std::string& path, const sdk::Camera& native, const char* what) {
  sdk::LabelImage labels = ReadLabelPng(path);
  CCGS_CHECK_INPUT(labels.width == native.width && labels.height == native.height,
                   path << ": " << what << " image is " << labels.width << "x" << labels.height
                        << " but its colour image is " << native.width << "x" << native.height);
  return labels;
}
}  // namespace

sdk::LabelImage Dataset::LabelsOfStoredImage(int i, const sdk::LabelImage& labels) const {
  const sdk::Camera working = CameraAt(i);
  const auto at = [](const sdk::LabelImage& image, int width, int height) {
    return image.width == width && image.height == height ? image : ResizeLabels(image, width, height);
  };
  const Undistorter* undistort = UndistorterOf(static_cast<std::size_t>(selected_[static_cast<std::size_t>(i)]));
  if (!undistort) return at(labels, working.width, working.height);
  const sdk::Camera& stored = undistort->distorted();
  return at(undistort->Labels(at(labels, stored.width, stored.height)), working.width, working.height);
}

sdk::MaskSet Dataset::LoadInstanceMasks(int i) const {
  const FrameFiles& files = FilesAt(i);
  CCGS_CHECK_INPUT(!files.instance.empty(), contents_.path << ": the dataset has no instance masks for frame "
                                                           << files.name);
  const sdk::Camera& native = contents_.cameras[static_cast<std::size_t>(selected_[static_cast<std::size_t>(i)])];
  sdk::MaskSet set;
  set.frame = i;
  set.labels = LabelsOfStoredImage(i, ReadStoredLabels(files.instance, native, "instance mask"));
  std::vector<std::pair<sdk::label_t, std::int64_t>> counts;
  std::vector<sdk::label_t> sorted = set.labels.pixels;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t k = 0; k < sorted.size();) {
    std::size_t end = k;
    while (end < sorted.size() && sorted[end] == sorted[k]) ++end;
    if (sorted[k] != sdk::kNoObject) set.masks.push_back({sorted[k], 1.0f, static_cast<std::int64_t>(end - k)});
    k = end;
  }
  return set;
}

sdk::LabelImage Dataset::LoadSemanticClasses(int i) const {
  const FrameFiles& files = FilesAt(i);
  CCGS_CHECK_INPUT(!files.semantic.empty(), contents_.path << ": the dataset has no semantic classes for frame "
                                                           << files.name);
  const sdk::Camera& native = contents_.cameras[static_cast<std::size_t>(selected_[static_cast<std::size_t>(i)])];
  return LabelsOfStoredImage(i, ReadStoredLabels(files.semantic, native, "semantic class"));
}

sdk::SegmentedPointCloud Dataset::LoadPointCloud() const {
  CCGS_CHECK_INPUT(HasPointCloud(), contents_.path << ": the dataset has no labelled point cloud");
  if (!contents_.scannet_segments_path.empty()) {
    return ReadScanNetInstances(
        {contents_.point_cloud_path, contents_.scannet_segments_path, contents_.scannet_aggregation_path});
  }
  return ReadInstanceGroundTruthPly(contents_.point_cloud_path);
}

std::vector<ObjectInfo> Dataset::LoadObjects() const {
  CCGS_CHECK_INPUT(HasObjects(), contents_.path << ": the dataset has no object list");
  return ReadObjectsJson(contents_.objects_path);
}

DatasetInfo Dataset::Info() const {
  DatasetInfo info;
  info.layout = layout();
  info.path = path();
  info.frame_count = size();
  info.source_frame_count = static_cast<int>(contents_.files.size());
  info.skipped_frames = contents_.skipped_frames;
  info.test_frames = static_cast<int>(FrameIndices(Split::kTest).size());
  if (const Undistorter* u = UndistorterOf(static_cast<std::size_t>(selected_.front()))) {
    info.camera_model = u->lens().model;
    info.undistorted = true;
    info.distortion = u->lens().parameters;
    info.distorted_fx = u->distorted().fx;
    info.distorted_fy = u->distorted().fy;
    info.distorted_cx = u->distorted().cx;
    info.distorted_cy = u->distorted().cy;
  }
  info.train_frames = info.frame_count - info.test_frames;
  const sdk::Frame first = LoadFrame(0);
  info.native_width = native_width_;
  info.native_height = native_height_;
  info.width = first.camera.width;
  info.height = first.camera.height;
  info.fx = first.camera.fx;
  info.fy = first.camera.fy;
  info.cx = first.camera.cx;
  info.cy = first.camera.cy;
  info.has_depth = !first.depth.empty();
  info.depth_width = first.depth.width;
  info.depth_height = first.depth.height;
  info.has_instance_masks = HasInstanceMasks();
  info.has_semantic_classes = HasSemanticClasses();
  info.has_point_cloud = HasPointCloud();
  info.point_cloud_file = contents_.point_cloud_path;
  info.has_mesh = HasMesh();
  info.has_objects = HasObjects();
  for (int i = 0; i < size(); ++i) {
    const sdk::Camera c = CameraAt(i);
    const std::array<double, 3> centre = {c.cam_to_world[3], c.cam_to_world[7], c.cam_to_world[11]};
    for (int a = 0; a < 3; ++a) {
      info.path_min[a] = i == 0 ? centre[a] : std::min(info.path_min[a], centre[a]);
      info.path_max[a] = i == 0 ? centre[a] : std::max(info.path_max[a], centre[a]);
    }
    if (i > 0) {
      const sdk::Camera p = CameraAt(i - 1);
      const double dx = centre[0] - p.cam_to_world[3], dy = centre[1] - p.cam_to_world[7],
                   dz = centre[2] - p.cam_to_world[11];
      info.path_length += std::sqrt(dx * dx + dy * dy + dz * dz);
    }
  }
  return info;
}

// ---------------------------------------------------------------------------------------------

std::string DetectLayout(const std::string& path) {
  const fs::path p(path);
  std::error_code ec;
  auto dir = [&](const fs::path& q) { return fs::is_directory(q, ec); };
  auto file = [&](const fs::path& q) { return fs::is_regular_file(q, ec); };
  if (dir(p / "rgb") && file(p / "traj_w_c.txt")) return "replica";
  if (dir(p / "color") && dir(p / "pose")) return "scannet";
  for (const fs::path& sparse : {p / "sparse" / "0", p / "sparse", p}) {
    if (file(sparse / "cameras.txt") || file(sparse / "cameras.bin")) return "colmap";
  }
  if (file(p / "transforms.json")) return "nerfstudio";
  // A Replica scene folder holding its Sequence_* folders.
  if (dir(p)) {
    for (const auto& entry : fs::directory_iterator(p, ec)) {
      if (entry.is_directory() && entry.path().filename().string().rfind("Sequence_", 0) == 0 &&
          file(entry.path() / "traj_w_c.txt")) {
        return "replica";
      }
    }
  }
  return "";
}

std::unique_ptr<Dataset> OpenDataset(const DatasetOptions& options) {
  options.Check();
  std::error_code ec;
  CCGS_CHECK_INPUT(fs::exists(options.path, ec), options.path << ": dataset folder not found");
  CCGS_CHECK_INPUT(fs::is_directory(options.path, ec), options.path << ": not a folder");
  const std::string layout = DetectLayout(options.path);
  Dataset::Contents contents;
  if (layout == "replica") {
    contents = ScanReplica(options.path);
  } else if (layout == "scannet") {
    contents = ScanScanNet(options.path);
  } else if (layout == "colmap") {
    contents = ScanColmap(options.path);
  } else if (layout == "nerfstudio") {
    contents = ScanNerfstudio(options.path);
  } else {
    CCGS_CHECK_INPUT(false, options.path << ": no known dataset layout found (expected Replica rgb/ + traj_w_c.txt, "
                                            "ScanNet color/ + pose/ + intrinsic/, a COLMAP sparse/0/ model "
                                            "with images/, or a nerfstudio transforms.json)");
  }
  return std::make_unique<Dataset>(std::move(contents), options);
}

std::string DatasetInfoJson(const DatasetInfo& info) {
  nlohmann::json j;
  j["layout"] = info.layout;
  j["path"] = info.path;
  j["frames"] = info.frame_count;
  j["frames_in_folder"] = info.source_frame_count;
  j["skipped_frames"] = info.skipped_frames;
  j["train_frames"] = info.train_frames;
  j["test_frames"] = info.test_frames;
  j["native_resolution"] = {info.native_width, info.native_height};
  j["resolution"] = {info.width, info.height};
  j["intrinsics"] = {{"fx", info.fx}, {"fy", info.fy}, {"cx", info.cx}, {"cy", info.cy}};
  j["camera_model"] = info.camera_model;
  j["undistorted"] = info.undistorted;
  if (info.undistorted) {
    nlohmann::json distortion = nlohmann::json::object();
    for (const auto& [name, value] : info.distortion) distortion[name] = value;
    j["distortion"] = distortion;
    j["distorted_intrinsics"] = {
        {"fx", info.distorted_fx}, {"fy", info.distorted_fy}, {"cx", info.distorted_cx}, {"cy", info.distorted_cy}};
  }
  j["depth"] = info.has_depth;
  if (info.has_depth) j["depth_resolution"] = {info.depth_width, info.depth_height};
  j["ground_truth"] = {{"instance_masks", info.has_instance_masks},
                       {"semantic_classes", info.has_semantic_classes},
                       {"point_cloud", info.has_point_cloud},
                       {"mesh", info.has_mesh},
                       {"objects", info.has_objects}};
  if (info.has_point_cloud) j["ground_truth"]["point_cloud_file"] = info.point_cloud_file;
  j["camera_path"] = {{"min", info.path_min}, {"max", info.path_max}, {"length", info.path_length}};
  return j.dump(2);
}

std::vector<ObjectInfo> ReadObjectsJson(const std::string& path) {
  const std::string text = internal::ReadTextFile(path);
  std::vector<ObjectInfo> out;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    for (const auto& o : j.at("objects")) {
      ObjectInfo info;
      info.id = o.at("id").get<sdk::label_t>();
      info.class_name = o.at("class_name").get<std::string>();
      const auto colour = o.at("colour");
      for (int c = 0; c < 3; ++c) info.colour[static_cast<std::size_t>(c)] = colour.at(c).get<std::uint8_t>();
      out.push_back(info);
    }
  } catch (const nlohmann::json::exception& e) {
    CCGS_CHECK_INPUT(false, path << ": malformed object list: " << e.what());
  }
  return out;
}

void WriteObjectsJson(const std::string& path, const std::vector<ObjectInfo>& objects) {
  nlohmann::json j;
  j["objects"] = nlohmann::json::array();
  for (const ObjectInfo& o : objects) {
    j["objects"].push_back({{"id", o.id}, {"class_name", o.class_name}, {"colour", {o.colour[0], o.colour[1], o.colour[2]}}});
  }
  core::WriteStreamAtomically(path, [&](std::ostream& out) { out << j.dump(2) << "\n"; }, false);
}

}  // namespace ccgs::io
