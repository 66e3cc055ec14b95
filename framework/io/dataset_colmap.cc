// A COLMAP model as 3DGS and Gaussian Grouping use it: sparse/0/{cameras,images}.{txt,bin} with
// images/ beside sparse/, and an optional object_mask/<image stem>.png (pixel value = object id).
// PINHOLE and SIMPLE_PINHOLE cameras are read as they are; SIMPLE_RADIAL, RADIAL, OPENCV and
// FULL_OPENCV ones are undistorted on load into pinhole frames (undistort.h), one undistortion per
// camera id shared by its images. The fisheye models are refused. COLMAP puts the centre of the
// top-left pixel at (0.5, 0.5); sdk::Camera puts it at (0, 0), so cx and cy are shifted by 0.5.
#include <algorithm>
#include <climits>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include "framework/core/check.h"
#include "framework/io/dataset.h"
#include "framework/io/dataset_internal.h"
#include "framework/io/image_io.h"
#include "framework/io/input_file.h"
#include "framework/io/limits.h"
#include "framework/io/undistort.h"

namespace ccgs::io {
namespace fs = std::filesystem;

namespace {

struct ColmapCamera {
  std::string model;
  int width = 0, height = 0;
  std::vector<double> params;
};

struct ColmapImage {
  std::string name;
  int camera_id = 0;
  double q[4] = {1, 0, 0, 0};  // w x y z, world-to-camera
  double t[3] = {0, 0, 0};
};

const char* ModelName(int id) {
  static const char* kNames[] = {"SIMPLE_PINHOLE", "PINHOLE", "SIMPLE_RADIAL", "RADIAL", "OPENCV", "OPENCV_FISHEYE",
                                 "FULL_OPENCV", "FOV", "SIMPLE_RADIAL_FISHEYE", "RADIAL_FISHEYE", "THIN_PRISM_FISHEYE"};
  return id >= 0 && id < 11 ? kNames[id] : "UNKNOWN";
}
int ModelParamCount(int id) {
  static const int kCounts[] = {3, 4, 4, 5, 8, 8, 12, 5, 4, 5, 12};
  return id >= 0 && id < 11 ? kCounts[id] : -1;
}

class BinaryReader {
 public:
  explicit BinaryReader(const fs::path& path) : path_(path), size_(RegularFileSize(path)), in_(path, std::ios::binary) {
    CCGS_CHECK_INPUT(in_, path.string() << ": cannot open for reading");
  }
  // Bytes not read yet: every declared count is checked against it before it is trusted.
  std::uint64_t remaining() {
    const std::streamoff at = in_.tellg();
    return at < 0 || static_cast<std::uint64_t>(at) > size_ ? 0 : size_ - static_cast<std::uint64_t>(at);
  }
  template <typename T>
  T Read() {
    T v{};
    in_.read(reinterpret_cast<char*>(&v), sizeof(T));
    CCGS_CHECK_INPUT(in_.gcount() == sizeof(T), path_.string() << ": truncated file");
    return v;
  }
  std::string ReadString() {
    std::string s;
    char ch = 0;
    while (true) {
      in_.get(ch);
      CCGS_CHECK_INPUT(in_, path_.string() << ": truncated file (unterminated image name)");
      if (ch == '\0') break;
      s.push_back(ch);
    }
    return s;
  }
  void Skip(std::uint64_t bytes) {
    // seekg past the end succeeds, so the check is ours.
    CCGS_CHECK_INPUT(bytes <= remaining(), path_.string() << ": truncated file");
    in_.seekg(static_cast<std::streamoff>(bytes), std::ios::cur);
    CCGS_CHECK_INPUT(in_, path_.string() << ": truncated file");
  }

 private:
  fs::path path_;
  std::uint64_t size_ = 0;
  std::ifstream in_;
};

// Lines that are neither empty nor comments, with their numbers. In images.txt the line after each
// image line lists its 2D points and may be empty, so empty lines are kept there.
std::vector<std::pair<int, std::string>> DataLines(const fs::path& path, bool keep_empty) {
  std::istringstream in(internal::ReadTextFile(path));
  std::vector<std::pair<int, std::string>> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty() && line[0] == '#') continue;
    if (!keep_empty && line.find_first_not_of(" \t") == std::string::npos) continue;
    out.emplace_back(n, line);
  }
  return out;
}

std::map<int, ColmapCamera> ReadCameras(const fs::path& sparse) {
  std::map<int, ColmapCamera> cameras;
  std::error_code ec;
  if (fs::is_regular_file(sparse / "cameras.bin", ec)) {
    const fs::path path = sparse / "cameras.bin";
    BinaryReader in(path);
    const auto count = in.Read<std::uint64_t>();
    // id, model, width, height and at least 3 parameters: 48 bytes a camera.
    CheckedByteCount(path, "the camera count", count, 48, in.remaining());
    for (std::uint64_t i = 0; i < count; ++i) {
      const std::uint32_t id = in.Read<std::uint32_t>();
      const int model = in.Read<std::int32_t>();
      ColmapCamera c;
      c.model = ModelName(model);
      const auto width = in.Read<std::uint64_t>(), height = in.Read<std::uint64_t>();
      CCGS_CHECK_INPUT(id <= INT_MAX, path.string() << ": camera id " << id << " is too large");
      CCGS_CHECK_INPUT(width > 0 && height > 0, path.string() << ": camera " << id << " has size " << width << "x" << height);
      CheckImageSize(path.string() + " (camera " + std::to_string(id) + ")", width, height);
      c.width = static_cast<int>(width);
      c.height = static_cast<int>(height);
      const int params = ModelParamCount(model);
      CCGS_CHECK_INPUT(params > 0, path.string() << ": camera " << id << " has unknown model id " << model);
      for (int p = 0; p < params; ++p) c.params.push_back(in.Read<double>());
      CCGS_CHECK_INPUT(cameras.emplace(static_cast<int>(id), c).second,
                       path.string() << ": camera " << id << " is defined twice");
    }
    return cameras;
  }
  const fs::path path = sparse / "cameras.txt";
  for (const auto& [n, line] : DataLines(path, false)) {
    std::istringstream words(line);
    int id = 0;
    ColmapCamera c;
    words >> id >> c.model >> c.width >> c.height;
    double v = 0;
    while (words >> v) c.params.push_back(v);
    CCGS_CHECK_INPUT(!words.fail() || words.eof(), path.string() << ": line " << n << ": malformed camera");
    CCGS_CHECK_INPUT(c.width > 0 && c.height > 0, path.string() << ": line " << n << ": malformed camera '" << line << "'");
    CheckImageSize(path.string() + ": line " + std::to_string(n), static_cast<std::uint64_t>(c.width),
                   static_cast<std::uint64_t>(c.height));
    CCGS_CHECK_INPUT(cameras.emplace(id, c).second, path.string() << ": line " << n << ": camera " << id
                                                                  << " is defined twice");
  }
  return cameras;
}

std::vector<ColmapImage> ReadImages(const fs::path& sparse) {
  std::vector<ColmapImage> images;
  std::error_code ec;
  if (fs::is_regular_file(sparse / "images.bin", ec)) {
    const fs::path path = sparse / "images.bin";
    BinaryReader in(path);
    const auto count = in.Read<std::uint64_t>();
    // id, quaternion, translation, camera id, a one-character name and the point count: 73 bytes.
    CheckedByteCount(path, "the image count", count, 73, in.remaining());
    for (std::uint64_t i = 0; i < count; ++i) {
      ColmapImage im;
      in.Read<std::uint32_t>();  // image id
      for (double& q : im.q) q = in.Read<double>();
      for (double& t : im.t) t = in.Read<double>();
      const std::uint32_t camera_id = in.Read<std::uint32_t>();
      CCGS_CHECK_INPUT(camera_id <= INT_MAX, path.string() << ": camera id " << camera_id << " is too large");
      im.camera_id = static_cast<int>(camera_id);
      im.name = in.ReadString();
      const auto points = in.Read<std::uint64_t>();
      // x, y (double) and point3D id (int64) per point
      in.Skip(CheckedByteCount(path, "the 2D point count of image '" + im.name + "'", points, 24, in.remaining()));
      images.push_back(im);
    }
    return images;
  }
  const fs::path path = sparse / "images.txt";
  const auto lines = DataLines(path, true);
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const auto& [n, line] = lines[k];
    if (line.find_first_not_of(" \t") == std::string::npos) continue;  // a stray blank line
    std::istringstream words(line);
    ColmapImage im;
    int id = 0;
    words >> id >> im.q[0] >> im.q[1] >> im.q[2] >> im.q[3] >> im.t[0] >> im.t[1] >> im.t[2] >> im.camera_id;
    std::getline(words >> std::ws, im.name);
    CCGS_CHECK_INPUT(!words.fail() && !im.name.empty(),
                     path.string() << ": line " << n << ": expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME, got '"
                                   << line << "'");
    while (!im.name.empty() && (im.name.back() == ' ' || im.name.back() == '\t')) im.name.pop_back();
    images.push_back(im);
    ++k;  // skip the POINTS2D line
  }
  return images;
}

std::array<double, 16> CamToWorld(const ColmapImage& im, const std::string& where) {
  double w = im.q[0], x = im.q[1], y = im.q[2], z = im.q[3];
  const double norm = std::sqrt(w * w + x * x + y * y + z * z);
  CCGS_CHECK_INPUT(std::isfinite(norm) && norm > 1e-9, where << ": image '" << im.name << "' has an invalid quaternion");
  w /= norm, x /= norm, y /= norm, z /= norm;
  // World-to-camera rotation R; camera-to-world is [R^T | -R^T t].
  const double r[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
                       2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                       2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
  std::array<double, 16> m{};
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) m[a * 4 + b] = r[b * 3 + a];
    m[a * 4 + 3] = -(r[0 * 3 + a] * im.t[0] + r[1 * 3 + a] * im.t[1] + r[2 * 3 + a] * im.t[2]);
  }
  m[15] = 1;
  return m;
}

// The pinhole camera (intrinsics only, COLMAP's pixel convention) and, for a distorted model, the
// lens, from a camera's parameters; throws naming the file, the camera and the model when the
// model is not a perspective one or its parameter count is wrong.
struct ColmapIntrinsics {
  sdk::Camera camera;
  std::optional<LensDistortion> lens;
};
ColmapIntrinsics Intrinsics(const ColmapCamera& cam, int id, const fs::path& cameras_file) {
  struct Model {
    const char* name;
    bool one_focal;                    // f instead of fx fy
    std::vector<const char*> extra;    // distortion parameter names after the principal point
  };
  static const Model kModels[] = {{"SIMPLE_PINHOLE", true, {}},
                                  {"PINHOLE", false, {}},
                                  {"SIMPLE_RADIAL", true, {"k"}},
                                  {"RADIAL", true, {"k1", "k2"}},
                                  {"OPENCV", false, {"k1", "k2", "p1", "p2"}},
                                  {"FULL_OPENCV", false, {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"}}};
  const Model* model = nullptr;
  for (const Model& m : kModels) {
    if (cam.model == m.name) model = &m;
  }
  if (model == nullptr) {
    const bool fisheye = cam.model == "SIMPLE_RADIAL_FISHEYE" || cam.model == "RADIAL_FISHEYE" ||
                         cam.model == "OPENCV_FISHEYE" || cam.model == "THIN_PRISM_FISHEYE" || cam.model == "FOV";
    CCGS_CHECK_INPUT(false, cameras_file.string()
                                << ": camera " << id << " uses the " << cam.model << " model"
                                << (fisheye ? ", a fisheye model, which ccgs does not undistort" : ", which ccgs does not know")
                                << "; supported: SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV "
                                   "(undistort the images first, e.g. colmap image_undistorter)");
  }
  const std::size_t expected = (model->one_focal ? 3 : 4) + model->extra.size();
  CCGS_CHECK_INPUT(cam.params.size() == expected, cameras_file.string()
                                                      << ": camera " << id << " (" << cam.model << ") needs " << expected
                                                      << " parameters, has " << cam.params.size());
  ColmapIntrinsics out;
  sdk::Camera& c = out.camera;
  c.width = cam.width;
  c.height = cam.height;
  std::size_t p = 0;
  c.fx = cam.params[p++];
  c.fy = model->one_focal ? c.fx : cam.params[p++];
  c.cx = cam.params[p++];
  c.cy = cam.params[p++];
  // A pinhole camera's focal length and centre are checked with every layout's (Dataset); a
  // distorted one's are needed before, to undistort.
  if (model->extra.empty()) return out;
  for (double v : cam.params) {
    CCGS_CHECK_INPUT(std::isfinite(v), cameras_file.string() << ": camera " << id << " has a non-finite parameter");
  }
  CCGS_CHECK_INPUT(c.fx > 0 && c.fy > 0, cameras_file.string() << ": camera " << id << " has focal length "
                                                               << c.fx << " x " << c.fy << " (must be positive)");
  LensDistortion lens;
  lens.model = cam.model;
  for (const char* name : model->extra) lens.parameters.emplace_back(name, cam.params[p++]);
  const std::size_t k = lens.parameters.size();
  // OpenCV's order k1 k2 p1 p2 [k3 k4 k5 k6]; the radial models have no tangential terms.
  if (k == 1) lens.opencv = {lens.parameters[0].second, 0, 0, 0};
  if (k == 2) lens.opencv = {lens.parameters[0].second, lens.parameters[1].second, 0, 0};
  if (k >= 4) {
    for (const auto& [name, value] : lens.parameters) lens.opencv.push_back(value);
  }
  out.lens = std::move(lens);
  return out;
}

}  // namespace

Dataset::Contents ScanColmap(const std::string& root) {
  const fs::path dir(root);
  std::error_code ec;
  fs::path sparse;
  for (const fs::path& s : {dir / "sparse" / "0", dir / "sparse", dir}) {
    if (fs::is_regular_file(s / "cameras.txt", ec) || fs::is_regular_file(s / "cameras.bin", ec)) {
      sparse = s;
      break;
    }
  }
  CCGS_CHECK_INPUT(!sparse.empty(), dir.string() << ": no sparse/0/cameras.txt or cameras.bin found");
  const bool binary = fs::is_regular_file(sparse / "images.bin", ec);
  const fs::path images_file = sparse / (binary ? "images.bin" : "images.txt");
  CCGS_CHECK_INPUT(binary || fs::is_regular_file(images_file, ec), images_file.string() << ": file not found");
  const fs::path cameras_file = sparse / (fs::is_regular_file(sparse / "cameras.bin", ec) ? "cameras.bin" : "cameras.txt");
  const std::map<int, ColmapCamera> cameras = ReadCameras(sparse);
  std::vector<ColmapImage> images = ReadImages(sparse);
  CCGS_CHECK_INPUT(!images.empty(), images_file.string() << ": the model registers no images (the dataset is empty)");
  std::sort(images.begin(), images.end(), [](const ColmapImage& a, const ColmapImage& b) { return a.name < b.name; });

  // images/ sits beside sparse/ (the model folder may be dir itself or dir/sparse[/0]).
  fs::path image_dir = dir / "images";
  CCGS_CHECK_INPUT(fs::is_directory(image_dir, ec), image_dir.string() << ": folder not found (COLMAP images)");
  const fs::path mask_dir = dir / "object_mask";
  const bool has_masks = fs::is_directory(mask_dir, ec);

  Dataset::Contents c;
  c.layout = "colmap";
  c.path = dir.string();
  c.cameras_file = cameras_file.string();
  // One pinhole camera (and undistortion) per camera id, checked even when no image uses it.
  std::map<int, std::pair<sdk::Camera, std::shared_ptr<const Undistorter>>> pinholes;
  bool any_distorted = false;
  for (const auto& [id, cam] : cameras) {
    ColmapIntrinsics in = Intrinsics(cam, id, cameras_file);
    in.camera.cx -= 0.5;
    in.camera.cy -= 0.5;
    std::shared_ptr<const Undistorter> undistort;
    if (in.lens) {
      undistort = std::make_shared<Undistorter>(in.camera, std::move(*in.lens),
                                                cameras_file.string() + ": camera " + std::to_string(id));
    }
    any_distorted = any_distorted || undistort != nullptr;
    pinholes[id] = {undistort ? undistort->pinhole() : in.camera, undistort};
  }
  for (const ColmapImage& im : images) {
    const auto it = cameras.find(im.camera_id);
    CCGS_CHECK_INPUT(it != cameras.end(), images_file.string() << ": image '" << im.name << "' uses camera "
                                                               << im.camera_id << ", which " << cameras_file.string()
                                                               << " does not define");
    const auto& [pinhole, undistort] = pinholes.at(im.camera_id);
    sdk::Camera camera = pinhole;
    camera.cam_to_world = CamToWorld(im, images_file.string());
    // Names come from the model file: subfolders are allowed (COLMAP keeps them), leaving
    // images/ is not.
    const fs::path name(im.name);
    CCGS_CHECK_INPUT(!name.is_absolute() && std::none_of(name.begin(), name.end(), [](const fs::path& part) {
                       return part == "..";
                     }),
                     images_file.string() << ": image name '" << im.name << "' leaves the images folder");
    FrameFiles f;
    f.rgb = (image_dir / im.name).string();
    f.name = fs::path(im.name).stem().string();
    CCGS_CHECK_INPUT(fs::exists(f.rgb, ec), f.rgb << ": file not found (listed in " << images_file.string() << ")");
    CheckRegularFile(f.rgb);
    if (has_masks) {
      const fs::path mask = mask_dir / fs::path(im.name).replace_extension(".png");
      CCGS_CHECK_INPUT(fs::is_regular_file(mask, ec), mask.string() << ": file not found (object mask of " << f.rgb << ")");
      f.instance = mask.string();
    }
    c.files.push_back(std::move(f));
    c.cameras.push_back(camera);
    c.undistorters.push_back(undistort);
  }
  if (!any_distorted) c.undistorters.clear();
  return c;
}

}  // namespace ccgs::io
