// The world's up direction in a field's own coordinates: estimated once per run from the camera
// poses and the segmented point cloud, stored in the field's sidecar, overridable by the user, and
// used by every exporter to stand the scene upright in the target format (glTF's +Y up).
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string>

#include "ccgs/sdk/types.h"

namespace ccgs::scene {

using Vec3d = std::array<double, 3>;
using Mat3d = std::array<double, 9>;  // row-major

// Where an up axis came from, as the sidecar and objects.json record it.
struct UpAxis {
  Vec3d up = {0, -1, 0};  // unit vector in field coordinates; OpenCV/COLMAP's -y when nothing else is known
  std::string source = "default";  // "default", "cameras", "cameras+plane", "config", "option"

  // "+z", "-y", … for an axis-aligned up, else "x,y,z" with 6 decimals.
  std::string Name() const;
};

// Parses "+x" "-x" "+y" "-y" "+z" "-z" (the sign may be left out for +) or three comma-separated
// components "x,y,z" (normalised; must not be zero). Throws ccgs::InputError naming `what` and the text.
Vec3d ParseUpAxis(const std::string& text, const std::string& what);

struct UpEstimateOptions {
  // An estimate within this angle of a coordinate axis becomes that axis exactly (so files of a
  // scene whose world is axis-aligned get clean coordinates).
  double snap_degrees = 3.0;
  // The dominant plane's normal must lie within this angle of the mean camera up to count as the
  // floor (or a table top): a wall never replaces the cameras' estimate.
  double plane_max_degrees = 25.0;
  // Points within this fraction of the cloud's extent (box diagonal) of a plane are on it.
  double plane_tolerance = 0.01;
  // The plane must hold at least this fraction of the sampled points to be trusted.
  double plane_min_fraction = 0.05;
  int plane_trials = 400;          // RANSAC hypotheses (fixed seed: the estimate is reproducible)
  std::size_t max_samples = 20000;  // points of the cloud looked at (every k-th)
  void Check() const;  // throws ccgs::InputError naming the field
};

struct UpEstimate {
  UpAxis axis;                     // the result (source "cameras" or "cameras+plane")
  Vec3d camera_up = {0, -1, 0};    // mean of the cameras' up directions (-y of each camera), unit
  double camera_spread_degrees = 0;  // mean angle between a camera's up and camera_up
  bool plane_used = false;         // the dominant horizontal plane refined the estimate
  Vec3d plane_normal = {0, 0, 0};  // its unit normal, oriented like camera_up (zero when none found)
  double plane_angle_degrees = 0;  // angle between plane_normal and camera_up
  double plane_fraction = 0;       // share of the sampled points on the plane
};

// Mean camera up (each camera's -y axis in the world, OpenCV convention), checked against the
// dominant plane of `points_xyz` ([N * 3]) whose normal is near it: when such a plane holds enough
// points its normal (least-squares refit over its inliers) is the up axis, else the cameras' mean.
// With no camera, or cameras whose ups cancel out, the default (-y) is returned with source "default".
UpEstimate EstimateUpAxis(std::span<const sdk::Camera> cameras, std::span<const float> points_xyz,
                          const UpEstimateOptions& options = {});

// The smallest rotation (row-major) that turns `up` into +Y (glTF's up); for up = -y, where every
// half turn is smallest, the half turn about x (the OpenCV → glTF convention). up = +z gives
// (x, y, z) → (x, z, −y), the conversion Blender's glTF and OBJ readers undo.
Mat3d RotationToYUp(const Vec3d& up);

}  // namespace ccgs::scene
