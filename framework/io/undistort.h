// Distorted perspective cameras turned into pinhole frames on load: COLMAP's SIMPLE_RADIAL,
// RADIAL, OPENCV and FULL_OPENCV models and nerfstudio's OPENCV (k1 k2 p1 p2 [k3]) are all
// OpenCV's distortion model, whose coefficients run k1 k2 p1 p2 [k3 [k4 k5 k6]] (k4..k6 the
// rational denominator, as in FULL_OPENCV). The model and its inverse are evaluated here as
// cv::initUndistortRectifyMap and cv::undistortPoints do (same tables, same fixed-point inverse,
// so OpenCV's calib3d module and its GUI and video dependencies are not needed); cv::remap
// resamples.
//
// The pinhole camera has the distorted image's size and the largest field of view in which every
// pixel sees the scene (no black border, a slight crop): the rectangle inscribed in the undistorted
// image of the border, what OpenCV's getOptimalNewCameraMatrix with alpha 0 finds, here from
// every border pixel rather than a 9x9 grid and with pixel centres spanning 0..w-1 on both sides
// (getOptimalNewCameraMatrix maps 0..w onto 0..w-1, which puts a border pixel outside). Colour is resampled bilinearly, depth and label images by nearest
// neighbour (no depth mixed across an edge, no invented ids). The remap tables (8 bytes a pixel)
// are computed on a camera's first image and kept in memory while all kept tables stay within
// 512 MiB; beyond that they are recomputed per image. Nothing is written to disk.
//
//   io::LensDistortion lens{"OPENCV", {{"k1", -0.1}, {"k2", 0.01}, {"p1", 0}, {"p2", 0}}, {-0.1, 0.01, 0, 0}};
//   auto undistort = std::make_shared<io::Undistorter>(distorted_camera, lens, "cameras.txt: camera 1");
//   sdk::Camera pinhole = undistort->pinhole();
//   sdk::ImageRgb8 rgb = undistort->Rgb(io::ReadImageRgb8(path));
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "ccgs/sdk/types.h"

namespace ccgs::io {

struct LensDistortion {
  std::string model;                                       // as the dataset names it, e.g. "SIMPLE_RADIAL"
  std::vector<std::pair<std::string, double>> parameters;  // as the dataset names them, for messages and `ccgs info`
  std::vector<double> opencv;                              // k1 k2 p1 p2 [k3 [k4 k5 k6]]: 4, 5 or 8 values
};

class Undistorter {
 public:
  // `distorted`: the size and intrinsics (pixel centres at integer coordinates) of the images as
  // stored. Throws ccgs::InputError naming `where` (the camera's file and id) when the distortion
  // folds the image, ccgs::Error when the coefficient count is not 4, 5 or 8.
  Undistorter(const sdk::Camera& distorted, LensDistortion lens, const std::string& where);
  ~Undistorter();

  const sdk::Camera& distorted() const { return distorted_; }
  // The undistorted camera: same size and pose, new intrinsics.
  const sdk::Camera& pinhole() const { return pinhole_; }
  const LensDistortion& lens() const { return lens_; }

  // Images of the distorted camera's size (checked), resampled into the pinhole camera. Thread-safe.
  sdk::ImageRgb8 Rgb(const sdk::ImageRgb8& image) const;
  sdk::DepthImage Depth(const sdk::DepthImage& depth) const;
  sdk::LabelImage Labels(const sdk::LabelImage& labels) const;

 private:
  struct Maps;
  std::shared_ptr<const Maps> maps() const;
  std::int64_t TableBytes() const;

  sdk::Camera distorted_, pinhole_;
  LensDistortion lens_;
  mutable std::mutex mutex_;
  mutable std::shared_ptr<const Maps> maps_;  // kept while the process-wide budget allows
};

}  // namespace ccgs::io
