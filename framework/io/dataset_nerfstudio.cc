// A nerfstudio dataset: transforms.json beside the images it names, as `ns-process-data` writes it
// (and the Blender-synthetic variant). Per frame: `file_path` (relative to the json's folder; a
// path without extension, as the Blender scenes write it, is tried with .png, .jpg and .jpeg),
// `transform_matrix` (4x4 camera-to-world in OpenGL axes: the camera looks down -Z with +Y up),
// optional `depth_file_path` (a 16-bit PNG in millimetres, at the colour image's size) and
// `mask_path` (read as the frame's instance mask: an id PNG, 0 = no object). Intrinsics `fl_x`,
// `fl_y`, `cx`, `cy`, `w`, `h` (or `camera_angle_x` / `camera_angle_y`, the size then read from the
// first image) and the distortion `k1 k2 p1 p2 [k3]` are global, or per frame where a frame gives
// them. `camera_model` OPENCV (the default), PINHOLE or SIMPLE_PINHOLE; distorted frames are
// undistorted on load (undistort.h). nerfstudio puts pixel centres at +0.5 as COLMAP does.
//
// Poses come out in OpenCV axes. When the json has `applied_transform` (the rotation
// ns-process-data applied to COLMAP's world), it is undone: the world is the one the poses were
// computed in, the frame nerfstudio's dataparser_transforms.json maps from. Frames are sorted by
// file_path, as nerfstudio's own reader does.
#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "framework/core/check.h"
#include "framework/io/dataset.h"
#include "framework/io/dataset_internal.h"
#include "framework/io/image_io.h"
#include "framework/io/input_file.h"
#include "framework/io/limits.h"
#include "framework/io/undistort.h"

namespace ccgs::io {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A 4x4 (or, with allow_3x4, a 3x4 completed by 0 0 0 1) matrix of numbers; throws naming `where`.
std::array<double, 16> Matrix4(const json& value, const std::string& where, bool allow_3x4) {
  const bool rows_ok = value.is_array() && (value.size() == 4 || (allow_3x4 && value.size() == 3));
  CCGS_CHECK_INPUT(rows_ok, where << " must be a 4x4" << (allow_3x4 ? " or 3x4" : "") << " matrix (a list of rows)");
  std::array<double, 16> m = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1};
  for (std::size_t r = 0; r < value.size(); ++r) {
    const json& row = value[r];
    CCGS_CHECK_INPUT(row.is_array() && row.size() == 4, where << ": row " << r << " must hold 4 numbers");
    for (std::size_t c = 0; c < 4; ++c) {
      CCGS_CHECK_INPUT(row[c].is_number(), where << ": row " << r << " column " << c << " is not a number");
      m[r * 4 + c] = row[c].get<double>();
    }
  }
  CCGS_CHECK_INPUT(internal::AllFinite(m), where << " is not finite");
  return m;
}

std::array<double, 16> Multiply(const std::array<double, 16>& a, const std::array<double, 16>& b) {
  std::array<double, 16> out{};
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      for (int k = 0; k < 4; ++k) out[r * 4 + c] += a[r * 4 + k] * b[k * 4 + c];
  return out;
}

// The inverse of a rigid transform [R | t]: [R^T | -R^T t].
std::array<double, 16> InverseRigid(const std::array<double, 16>& m) {
  std::array<double, 16> out = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out[r * 4 + c] = m[c * 4 + r];
    out[r * 4 + 3] = -(m[0 * 4 + r] * m[3] + m[1 * 4 + r] * m[7] + m[2 * 4 + r] * m[11]);
  }
  return out;
}

// A relative path inside the json's folder; `extensions` are tried when the path itself is no file.
fs::path FrameFile(const fs::path& dir, const json& frame, const char* key, const std::string& where,
                   const std::vector<std::string>& extensions) {
  CCGS_CHECK_INPUT(frame[key].is_string(), where << ": " << key << " must be a string");
  const std::string text = frame[key].get<std::string>();
  const fs::path rel(text);
  CCGS_CHECK_INPUT(!text.empty() && !rel.is_absolute() &&
                       std::none_of(rel.begin(), rel.end(), [](const fs::path& part) { return part == ".."; }),
                   where << ": " << key << " '" << text << "' leaves the dataset folder");
  const fs::path path = (dir / rel).lexically_normal();
  std::error_code ec;
  if (fs::exists(path, ec)) {
    CheckRegularFile(path);
    return path;
  }
  for (const std::string& ext : extensions) {
    const fs::path with = path.string() + ext;
    if (fs::exists(with, ec)) {
      CheckRegularFile(with);
      return with;
    }
  }
  std::string tried;
  for (const std::string& ext : extensions) tried += (tried.empty() ? "" : ", ") + ext;
  CCGS_CHECK_INPUT(false, where << ": " << key << " '" << text << "': " << path.string() << " not found"
                                << (tried.empty() ? "" : " (also tried " + tried + ")"));
  return {};
}

struct Entry {
  std::string sort_key;
  FrameFiles files;
  sdk::Camera camera;
  std::shared_ptr<const Undistorter> undistort;
};

}  // namespace

Dataset::Contents ScanNerfstudio(const std::string& root) {
  const fs::path dir(root);
  const fs::path file = dir / "transforms.json";
  const std::string name = file.string();
  json meta;
  const std::string text = internal::ReadTextFile(file);
  try {
    meta = json::parse(text);
  } catch (const json::exception& e) {
    // Python's json module writes NaN and Infinity, which JSON has no words for.
    const bool python_non_finite = text.find("NaN") != std::string::npos || text.find("Infinity") != std::string::npos;
    CCGS_CHECK_INPUT(false, name << ": not valid JSON: " << e.what()
                                 << (python_non_finite ? " (NaN and Infinity, as Python writes them, are not JSON numbers: "
                                                         "a frame with a non-finite pose must be left out)"
                                                       : ""));
  }
  CCGS_CHECK_INPUT(meta.is_object(), name << ": expected a JSON object with a \"frames\" list");
  CCGS_CHECK_INPUT(meta.contains("frames") && meta["frames"].is_array(), name << ": no \"frames\" list");
  CCGS_CHECK_INPUT(!meta["frames"].empty(), name << ": the \"frames\" list is empty (the dataset is empty)");

  const std::string model = meta.contains("camera_model") && meta["camera_model"].is_string()
                                ? meta["camera_model"].get<std::string>()
                                : "OPENCV";
  CCGS_CHECK_INPUT(model == "OPENCV" || model == "PINHOLE" || model == "SIMPLE_PINHOLE",
                   name << ": camera_model " << model
                        << (model == "OPENCV_FISHEYE" ? " is a fisheye model, which ccgs does not undistort"
                                                      : " is not supported")
                        << "; supported: OPENCV, PINHOLE, SIMPLE_PINHOLE");

  std::array<double, 16> world_from_json = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  if (meta.contains("applied_transform")) {
    const std::string where = name + ": applied_transform";
    const std::array<double, 16> applied = Matrix4(meta["applied_transform"], where, true);
    internal::CheckRigid(applied, where);
    world_from_json = InverseRigid(applied);
  }

  std::optional<std::pair<int, int>> probed_size;  // of the first image, when w and h are not given
  std::map<std::vector<double>, std::shared_ptr<const Undistorter>> undistorters;
  std::vector<Entry> entries;
  bool any_depth = false, any_mask = false;
  for (const json& frame : meta["frames"]) {
    any_depth = any_depth || (frame.is_object() && frame.contains("depth_file_path"));
    any_mask = any_mask || (frame.is_object() && frame.contains("mask_path"));
  }
  const json& frames = meta["frames"];
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const json& frame = frames[i];
    std::string where = name + ": frames[" + std::to_string(i) + "]";
    CCGS_CHECK_INPUT(frame.is_object(), where << " is not an object");
    CCGS_CHECK_INPUT(frame.contains("file_path"), where << " has no file_path");
    if (frame["file_path"].is_string()) where += " ('" + frame["file_path"].get<std::string>() + "')";
    CCGS_CHECK_INPUT(frame.contains("transform_matrix"), where << " has no transform_matrix");

    Entry e;
    const fs::path rgb = FrameFile(dir, frame, "file_path", where, {".png", ".jpg", ".jpeg"});
    e.sort_key = frame["file_path"].get<std::string>();
    e.files.rgb = rgb.string();
    e.files.name = rgb.stem().string();
    if (any_depth) {
      CCGS_CHECK_INPUT(frame.contains("depth_file_path"), where << " has no depth_file_path (other frames have one)");
      e.files.depth = FrameFile(dir, frame, "depth_file_path", where, {}).string();
    }
    if (any_mask) {
      CCGS_CHECK_INPUT(frame.contains("mask_path"), where << " has no mask_path (other frames have one)");
      e.files.instance = FrameFile(dir, frame, "mask_path", where, {}).string();
    }

    // A frame's own value, else the global one.
    const auto value = [&](const char* key) -> std::optional<double> {
      const json* v = frame.contains(key) ? &frame[key] : meta.contains(key) ? &meta[key] : nullptr;
      if (v == nullptr) return std::nullopt;
      CCGS_CHECK_INPUT(v->is_number(), where << ": " << key << " is not a number");
      const double d = v->get<double>();
      CCGS_CHECK_INPUT(std::isfinite(d), where << ": " << key << " is not finite");
      return d;
    };
    std::optional<double> w = value("w"), h = value("h");
    if (!w || !h) {
      if (!probed_size) {
        const ImageFileInfo info = ReadImageInfo(rgb);
        probed_size = std::make_pair(info.width, info.height);
      }
      if (!w) w = probed_size->first;
      if (!h) h = probed_size->second;
    }
    CCGS_CHECK_INPUT(*w >= 1 && *h >= 1 && *w == std::floor(*w) && *h == std::floor(*h),
                     where << ": image size " << *w << "x" << *h << " is not a positive whole size");
    CheckImageSize(where, static_cast<std::uint64_t>(*w), static_cast<std::uint64_t>(*h));
    sdk::Camera& camera = e.camera;
    camera.width = static_cast<int>(*w);
    camera.height = static_cast<int>(*h);
    const auto focal = [&](const char* fl, const char* angle, double size) -> std::optional<double> {
      if (const auto f = value(fl)) return f;
      if (const auto a = value(angle)) {
        CCGS_CHECK_INPUT(*a > 0 && *a < M_PI, where << ": " << angle << " " << *a << " is not an angle in (0, pi)");
        return 0.5 * size / std::tan(0.5 * *a);
      }
      return std::nullopt;
    };
    const std::optional<double> fx = focal("fl_x", "camera_angle_x", camera.width);
    CCGS_CHECK_INPUT(fx.has_value(), where << ": no fl_x or camera_angle_x (the focal length)");
    const std::optional<double> fy = focal("fl_y", "camera_angle_y", camera.height);
    camera.fx = *fx;
    camera.fy = fy.value_or(*fx);
    CCGS_CHECK_INPUT(camera.fx > 0 && camera.fy > 0,
                     where << ": focal length " << camera.fx << " x " << camera.fy << " must be positive");
    camera.cx = value("cx").value_or(camera.width / 2.0) - 0.5;
    camera.cy = value("cy").value_or(camera.height / 2.0) - 0.5;

    const double k1 = value("k1").value_or(0), k2 = value("k2").value_or(0), k3 = value("k3").value_or(0),
                 k4 = value("k4").value_or(0), p1 = value("p1").value_or(0), p2 = value("p2").value_or(0);
    CCGS_CHECK_INPUT(k4 == 0, where << ": k4 " << k4
                                    << " (an r^8 radial term) is not supported for the " << model
                                    << " model; only k1 k2 k3 p1 p2");
    if (k1 != 0 || k2 != 0 || k3 != 0 || p1 != 0 || p2 != 0) {
      std::vector<double> key = {static_cast<double>(camera.width), static_cast<double>(camera.height),
                                 camera.fx, camera.fy, camera.cx, camera.cy, k1, k2, p1, p2, k3};
      auto& undistort = undistorters[key];
      if (!undistort) {
        LensDistortion lens;
        lens.model = model;
        lens.parameters = {{"k1", k1}, {"k2", k2}, {"p1", p1}, {"p2", p2}};
        lens.opencv = {k1, k2, p1, p2};
        if (k3 != 0) {
          lens.parameters.emplace_back("k3", k3);
          lens.opencv.push_back(k3);
        }
        undistort = std::make_shared<Undistorter>(camera, std::move(lens), where);
      }
      e.undistort = undistort;
      camera = undistort->pinhole();
    }

    // OpenGL axes to OpenCV ones: the camera's y and z axes flip.
    const std::string pose_where = where + ": transform_matrix";
    std::array<double, 16> pose = Multiply(world_from_json, Matrix4(frame["transform_matrix"], pose_where, false));
    for (int r = 0; r < 3; ++r) {
      pose[r * 4 + 1] = -pose[r * 4 + 1];
      pose[r * 4 + 2] = -pose[r * 4 + 2];
    }
    internal::CheckRigid(pose, pose_where);
    camera.cam_to_world = pose;
    entries.push_back(std::move(e));
  }
  std::stable_sort(entries.begin(), entries.end(),
                   [](const Entry& a, const Entry& b) { return a.sort_key < b.sort_key; });

  Dataset::Contents c;
  c.layout = "nerfstudio";
  c.path = dir.string();
  c.cameras_file = name;
  for (Entry& e : entries) {
    c.files.push_back(std::move(e.files));
    c.cameras.push_back(e.camera);
    if (any_depth) c.depth_cameras.push_back(e.camera);
    c.undistorters.push_back(e.undistort);
  }
  if (undistorters.empty()) c.undistorters.clear();
  return c;
}

}  // namespace ccgs::io
