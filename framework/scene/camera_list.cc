#include "framework/scene/camera_list.h"

#include <nlohmann/json.hpp>
#include <array>
#include <cmath>
#include <fstream>
#include <string>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"

namespace ccgs::scene {
namespace {

using nlohmann::json;

// "cameras.json: camera 3: " — the prefix of every message about one entry.
std::string Where(const std::filesystem::path& path, std::size_t index) {
  return path.string() + ": camera " + std::to_string(index) + ": ";
}

double Number(const json& entry, const char* key, const std::string& where) {
  CCGS_CHECK_INPUT(entry.contains(key), where << "'" << key << "' is missing");
  const json& v = entry[key];
  CCGS_CHECK_INPUT(v.is_number(), where << "'" << key << "' is " << v.dump() << ", not a number");
  const double d = v.get<double>();
  CCGS_CHECK_INPUT(std::isfinite(d), where << "'" << key << "' is not finite");
  return d;
}

int Size(const json& entry, const char* key, const std::string& where) {
  const double d = Number(entry, key, where);
  CCGS_CHECK_INPUT(d >= 1 && d <= 65536 && d == std::floor(d),
                   where << "'" << key << "' is " << entry[key].dump() << ", not a whole number of pixels in [1, 65536]");
  return static_cast<int>(d);
}

// The 3 x 4 [R | t] of 3DGS's "rotation" and "position".
json PoseFromRotationAndPosition(const json& entry, const std::string& where) {
  const json& r = entry["rotation"];
  const json& t = entry["position"];
  CCGS_CHECK_INPUT(r.is_array() && r.size() == 3, where << "'rotation' must be a list of 3 rows of 3 numbers");
  CCGS_CHECK_INPUT(t.is_array() && t.size() == 3, where << "'position' must be a list of 3 numbers");
  json m = json::array();
  for (std::size_t i = 0; i < 3; ++i) {
    CCGS_CHECK_INPUT(r[i].is_array() && r[i].size() == 3, where << "'rotation' row " << i << " must be a list of 3 numbers");
    m.push_back({r[i][0], r[i][1], r[i][2], t[i]});
  }
  return m;
}

std::array<double, 16> Pose(const json& entry, const std::string& where) {
  const bool gaussian_splatting = !entry.contains("camera_to_world") && entry.contains("rotation") &&
                                  entry.contains("position");
  CCGS_CHECK_INPUT(gaussian_splatting || entry.contains("camera_to_world"),
                   where << "'camera_to_world' is missing (or 'rotation' and 'position')");
  const json m = gaussian_splatting ? PoseFromRotationAndPosition(entry, where) : entry["camera_to_world"];
  CCGS_CHECK_INPUT(m.is_array() && (m.size() == 3 || m.size() == 4),
                   where << "'camera_to_world' must be a list of 3 or 4 rows of 4 numbers");
  std::array<double, 16> pose = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1};
  for (std::size_t r = 0; r < m.size(); ++r) {
    CCGS_CHECK_INPUT(m[r].is_array() && m[r].size() == 4,
                     where << "'camera_to_world' row " << r << " must be a list of 4 numbers");
    for (std::size_t c = 0; c < 4; ++c) {
      CCGS_CHECK_INPUT(m[r][c].is_number() && std::isfinite(m[r][c].get<double>()),
                       where << "'camera_to_world' row " << r << " column " << c << " is " << m[r][c].dump()
                             << ", not a finite number");
      pose[4 * r + c] = m[r][c].get<double>();
    }
  }
  CCGS_CHECK_INPUT(pose[12] == 0 && pose[13] == 0 && pose[14] == 0 && pose[15] == 1,
                   where << "'camera_to_world' last row must be 0, 0, 0, 1");
  // R^T R = I and det R = +1: a rotation, not a reflection or a scaled frame.
  double worst = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double dot = 0;
      for (int k = 0; k < 3; ++k) dot += pose[4 * k + i] * pose[4 * k + j];
      worst = std::max(worst, std::abs(dot - (i == j ? 1.0 : 0.0)));
    }
  const double det = pose[0] * (pose[5] * pose[10] - pose[6] * pose[9]) -
                     pose[1] * (pose[4] * pose[10] - pose[6] * pose[8]) +
                     pose[2] * (pose[4] * pose[9] - pose[5] * pose[8]);
  CCGS_CHECK_INPUT(worst <= 1e-3 && det > 0,
                   where << "'camera_to_world' rotation is not a proper rotation (|R^T R - I| = " << worst
                         << ", det = " << det << ")");
  return pose;
}

}  // namespace

std::vector<sdk::Camera> ReadCameraList(const std::filesystem::path& path) {
  std::ifstream in(path);
  CCGS_CHECK_INPUT(in, path.string() << ": cannot open the camera list");
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::parse_error& e) {
    throw InputError(path.string() + ": not valid JSON (" + e.what() + ")");
  }
  if (doc.is_object() && doc.contains("cameras")) doc = doc["cameras"];
  CCGS_CHECK_INPUT(doc.is_array(), path.string() << ": expected a list of cameras (or {\"cameras\": [...]})");
  CCGS_CHECK_INPUT(!doc.empty(), path.string() << ": the camera list is empty");
  std::vector<sdk::Camera> cameras;
  for (std::size_t i = 0; i < doc.size(); ++i) {
    const std::string where = Where(path, i);
    const json& e = doc[i];
    CCGS_CHECK_INPUT(e.is_object(), where << "expected an object");
    sdk::Camera c;
    c.width = Size(e, "width", where);
    c.height = Size(e, "height", where);
    c.fx = Number(e, "fx", where);
    c.fy = Number(e, "fy", where);
    CCGS_CHECK_INPUT(c.fx > 0 && c.fy > 0, where << "focal lengths must be positive (fx " << c.fx << ", fy " << c.fy << ")");
    // 3DGS's own cameras.json has no principal point: the image centre.
    c.cx = e.contains("cx") || !e.contains("rotation") ? Number(e, "cx", where) : (c.width - 1) / 2.0;
    c.cy = e.contains("cy") || !e.contains("rotation") ? Number(e, "cy", where) : (c.height - 1) / 2.0;
    c.cam_to_world = Pose(e, where);
    cameras.push_back(c);
  }
  return cameras;
}

void WriteCameraList(const std::filesystem::path& path, const std::vector<sdk::Camera>& cameras) {
  json doc = json::array();
  for (const sdk::Camera& c : cameras) {
    json m = json::array();
    for (int r = 0; r < 4; ++r)
      m.push_back({c.cam_to_world[4 * r], c.cam_to_world[4 * r + 1], c.cam_to_world[4 * r + 2],
                   c.cam_to_world[4 * r + 3]});
    doc.push_back({{"width", c.width}, {"height", c.height}, {"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx},
                   {"cy", c.cy}, {"camera_to_world", m}});
  }
  core::WriteStreamAtomically(path, [&](std::ostream& out) { out << doc.dump(1) << "\n"; },
                              false);
}

}  // namespace ccgs::scene
