// The plain data types that cross the plugin boundary: images, cameras, frames, masks, pointmaps,
// segmented point clouds and the Gaussian field. Standard library only; every buffer is a flat
// std::vector with its layout stated beside it, so a kernel can take the raw pointer.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace ccgs::sdk {

// Object id in masks, point clouds and fields. 0 means "no object".
using label_t = std::int32_t;
inline constexpr label_t kNoObject = 0;
inline constexpr label_t kMaxLabel = std::numeric_limits<label_t>::max();

// Index of a frame within its sequence.
using frame_t = std::int32_t;
inline constexpr frame_t kInvalidFrame = -1;

// An owned, interleaved image: pixel (x, y), channel c lives at pixels[(y * width + x) * channels + c].
template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<T> pixels;

  Image() = default;
  Image(int w, int h, int c, T fill = T{})
      : width(w), height(h), channels(c), pixels(static_cast<std::size_t>(w) * h * c, fill) {}

  bool empty() const { return pixels.empty(); }
  std::size_t pixel_count() const { return static_cast<std::size_t>(width) * height; }
  T* at(int x, int y) { return pixels.data() + (static_cast<std::size_t>(y) * width + x) * channels; }
  const T* at(int x, int y) const {
    return pixels.data() + (static_cast<std::size_t>(y) * width + x) * channels;
  }
};

using ImageRgb8 = Image<std::uint8_t>;  // 3 channels, sRGB 0..255
using ImageRgbF = Image<float>;         // 3 channels, linear-ish 0..1 as the renderer uses it
using DepthImage = Image<float>;        // 1 channel, metres along the optical axis, 0 = no reading
using LabelImage = Image<label_t>;      // 1 channel, object id per pixel, kNoObject = none

// A non-owning read-only view of an Image, for functions that accept any image-like buffer.
template <typename T>
struct ImageView {
  int width = 0;
  int height = 0;
  int channels = 0;
  const T* pixels = nullptr;

  ImageView() = default;
  ImageView(const Image<T>& image)  // NOLINT: implicit on purpose, an Image is a view of itself
      : width(image.width), height(image.height), channels(image.channels), pixels(image.pixels.data()) {}
  ImageView(int w, int h, int c, const T* p) : width(w), height(h), channels(c), pixels(p) {}
  const T* at(int x, int y) const { return pixels + (static_cast<std::size_t>(y) * width + x) * channels; }
};

// Pinhole camera with OpenCV axes (x right, y down, z forward). Intrinsics are in pixels for an image
// of width x height; pixel centres are at integer coordinates.
struct Camera {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  // Camera-to-world rigid transform, row-major 4x4.
  std::array<double, 16> cam_to_world = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
};

// One posed frame. Depth, when present, may have its own resolution; depth_camera then holds the
// intrinsics at that resolution (same pose as camera).
struct Frame {
  frame_t index = kInvalidFrame;
  std::string name;  // stem of the source image, for messages and output names
  Camera camera;
  ImageRgb8 rgb;
  DepthImage depth;  // empty when the dataset has no depth
  Camera depth_camera;
};

struct MaskInfo {
  label_t id = kNoObject;
  float score = 1.0f;      // segmenter confidence in [0, 1]
  std::int64_t area = 0;   // pixel count in the label image
};

// Instance masks of one frame as a label image (non-overlapping) plus per-mask info.
struct MaskSet {
  frame_t frame = kInvalidFrame;
  LabelImage labels;            // same size as the frame's RGB image
  std::vector<MaskInfo> masks;  // one entry per id present in labels, ascending id
};

// Per-pixel 3D points in the sequence's world frame.
struct Pointmap {
  frame_t frame = kInvalidFrame;
  int width = 0;
  int height = 0;
  std::vector<float> xyz;         // [H * W * 3], row-major pixels
  std::vector<float> confidence;  // [H * W], 0 = no valid point
};

// The segmented point cloud P^s: points with colour and the object id they were assigned.
struct SegmentedPointCloud {
  std::vector<float> xyz;          // [N * 3]
  std::vector<std::uint8_t> rgb;   // [N * 3]
  std::vector<label_t> labels;     // [N]
  std::size_t size() const { return labels.size(); }
};

// Number of SH coefficients per colour channel for a degree.
constexpr int ShCoefficientCount(int degree) { return (degree + 1) * (degree + 1); }

// A 3D Gaussian segmentation field as a structure of arrays, in the same conventions as the 3DGS
// PLY layout: log-scales, (w, x, y, z) quaternions, opacity logits, raw SH coefficients.
struct GaussianField {
  int sh_degree = 0;      // 0..3
  int identity_dim = 16;  // length of each identity encoding
  std::vector<float> means;           // [N * 3]
  std::vector<float> log_scales;      // [N * 3]
  std::vector<float> rotations;       // [N * 4], w x y z, not necessarily normalised
  std::vector<float> opacity_logits;  // [N]
  // [N * ShCoefficientCount(sh_degree) * 3]: per Gaussian, coefficient-major, RGB innermost.
  // Coefficient 0 is the DC term (colour = 0.5 + 0.28209479 * dc).
  std::vector<float> sh;
  std::vector<float> identity;  // [N * identity_dim]
  std::vector<label_t> labels;  // [N], kNoObject = unlabelled
  // Identity classifier: class k's logit = dot(weights[k * identity_dim ...], s) + bias[k].
  std::vector<float> classifier_weights;  // [K * identity_dim]
  std::vector<float> classifier_bias;     // [K]
  std::vector<label_t> class_labels;      // [K], object id of each classifier class

  std::size_t size() const { return opacity_logits.size(); }
  int sh_coefficients() const { return ShCoefficientCount(sh_degree); }
};

}  // namespace ccgs::sdk
