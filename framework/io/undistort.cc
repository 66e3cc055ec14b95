#include "framework/io/undistort.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>

#include "framework/core/check.h"

namespace ccgs::io {

struct Undistorter::Maps {
  cv::Mat x, y;  // CV_32FC1: for each undistorted pixel, where it lies in the distorted image
};

namespace {

// OpenCV's distortion model on normalised coordinates (x, y) -> (xd, yd), coefficients
// k1 k2 p1 p2 [k3 [k4 k5 k6]] (what cv::projectPoints and cv::initUndistortRectifyMap apply).
struct Coefficients {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0, k4 = 0, k5 = 0, k6 = 0;
  explicit Coefficients(const std::vector<double>& c) {
    double* fields[] = {&k1, &k2, &p1, &p2, &k3, &k4, &k5, &k6};
    for (std::size_t i = 0; i < c.size() && i < 8; ++i) *fields[i] = c[i];
  }
  // The radial factor's numerator over its denominator.
  double Radial(double r2) const {
    return (1 + r2 * (k1 + r2 * (k2 + r2 * k3))) / (1 + r2 * (k4 + r2 * (k5 + r2 * k6)));
  }
  void Distort(double x, double y, double* xd, double* yd) const {
    const double r2 = x * x + y * y, radial = Radial(r2);
    *xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    *yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  }
  // The inverse by fixed-point iteration from the distorted point itself, as cv::undistortPoints
  // does: x = (xd - tangential(x)) / radial(x), at most 100 steps, until the point distorts back
  // to within 1e-14 of (xd, yd); a negative radial factor (a folded lens) gives (xd, yd) back.
  void Undistort(double xd, double yd, double* x_out, double* y_out) const {
    double x = xd, y = yd;
    for (int step = 0; step < 100; ++step) {
      const double r2 = x * x + y * y, radial = Radial(r2);
      if (!(radial > 0)) {
        x = xd, y = yd;
        break;
      }
      const double dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x), dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
      x = (xd - dx) / radial;
      y = (yd - dy) / radial;
      double ex = 0, ey = 0;
      Distort(x, y, &ex, &ey);
      if (std::hypot(ex - xd, ey - yd) < 1e-14) break;
    }
    *x_out = x, *y_out = y;
  }
};

template <typename T>
sdk::Image<T> Remap(const sdk::Image<T>& in, const sdk::Camera& camera, const cv::Mat& x, const cv::Mat& y,
                    int depth, int interpolation, int border) {
  CCGS_CHECK(in.width == camera.width && in.height == camera.height,
             "undistortion of a " << in.width << "x" << in.height << " image for a " << camera.width << "x"
                                  << camera.height << " camera");
  const int type = CV_MAKETYPE(depth, in.channels);
  const cv::Mat src(in.height, in.width, type, const_cast<T*>(in.pixels.data()));
  sdk::Image<T> out(in.width, in.height, in.channels);
  cv::Mat dst(out.height, out.width, type, out.pixels.data());
  cv::remap(src, dst, x, y, interpolation, border);
  CCGS_CHECK(dst.data == reinterpret_cast<uchar*>(out.pixels.data()), "remap reallocated its output");
  return out;
}

}  // namespace

Undistorter::Undistorter(const sdk::Camera& distorted, LensDistortion lens, const std::string& where)
    : distorted_(distorted), pinhole_(distorted), lens_(std::move(lens)) {
  const std::size_t n = lens_.opencv.size();
  CCGS_CHECK(n == 4 || n == 5 || n == 8, "OpenCV distortion needs 4, 5 or 8 coefficients, got " << n);
  // Every pixel centre on the image's border, undistorted to normalised coordinates.
  const int w = distorted.width, h = distorted.height;
  std::vector<cv::Point2d> border;
  for (int x = 0; x < w; ++x) border.emplace_back(x, 0), border.emplace_back(x, h - 1);
  for (int y = 0; y < h; ++y) border.emplace_back(0, y), border.emplace_back(w - 1, y);
  const Coefficients k(lens_.opencv);
  std::vector<cv::Point2d> normalised(border.size());
  for (std::size_t i = 0; i < border.size(); ++i) {
    k.Undistort((border[i].x - distorted.cx) / distorted.fx, (border[i].y - distorted.cy) / distorted.fy,
                &normalised[i].x, &normalised[i].y);
  }
  // The inscribed rectangle: inside the left, right, top and bottom edges' images.
  double left = -1e300, right = 1e300, top = -1e300, bottom = 1e300;
  for (std::size_t i = 0; i < border.size(); ++i) {
    const cv::Point2d& p = normalised[i];
    if (border[i].x == 0) left = std::max(left, p.x);
    if (border[i].x == w - 1) right = std::min(right, p.x);
    if (border[i].y == 0) top = std::max(top, p.y);
    if (border[i].y == h - 1) bottom = std::min(bottom, p.y);
  }
  CCGS_CHECK_INPUT(std::isfinite(left) && std::isfinite(right) && std::isfinite(top) && std::isfinite(bottom) &&
                       right > left && bottom > top && w > 1 && h > 1,
                   where << ": the " << lens_.model << " distortion folds the image; it cannot be undistorted");
  pinhole_.fx = (w - 1) / (right - left);
  pinhole_.fy = (h - 1) / (bottom - top);
  pinhole_.cx = -pinhole_.fx * left;
  pinhole_.cy = -pinhole_.fy * top;
}

namespace {
// Remap tables kept across all undistorters: 512 MiB (16 cameras of 2000x2000). Beyond it, a
// camera's tables are computed for each image and dropped (COLMAP often has one camera per image).
constexpr std::int64_t kTableBudgetBytes = std::int64_t{512} << 20;
std::atomic<std::int64_t> table_bytes_kept{0};
}  // namespace

Undistorter::~Undistorter() {
  if (maps_) table_bytes_kept -= TableBytes();
}

std::int64_t Undistorter::TableBytes() const {
  return std::int64_t{2} * static_cast<std::int64_t>(sizeof(float)) * distorted_.width * distorted_.height;
}

std::shared_ptr<const Undistorter::Maps> Undistorter::maps() const {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (maps_) return maps_;
  }
  auto maps = std::make_shared<Maps>();
  // For each pinhole pixel, where its ray meets the distorted image.
  const int w = distorted_.width, h = distorted_.height;
  maps->x.create(h, w, CV_32FC1);
  maps->y.create(h, w, CV_32FC1);
  const Coefficients k(lens_.opencv);
  for (int v = 0; v < h; ++v) {
    float* mx = maps->x.ptr<float>(v);
    float* my = maps->y.ptr<float>(v);
    const double y = (v - pinhole_.cy) / pinhole_.fy;
    for (int u = 0; u < w; ++u) {
      double xd = 0, yd = 0;
      k.Distort((u - pinhole_.cx) / pinhole_.fx, y, &xd, &yd);
      mx[u] = static_cast<float>(distorted_.fx * xd + distorted_.cx);
      my[u] = static_cast<float>(distorted_.fy * yd + distorted_.cy);
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (maps_) return maps_;  // another thread was first
  const std::int64_t bytes = TableBytes();
  if (table_bytes_kept.fetch_add(bytes) + bytes <= kTableBudgetBytes) {
    maps_ = maps;
  } else {
    table_bytes_kept -= bytes;
  }
  return maps;
}

sdk::ImageRgb8 Undistorter::Rgb(const sdk::ImageRgb8& image) const {
  const auto m = maps();
  return Remap(image, distorted_, m->x, m->y, CV_8U, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
}

sdk::DepthImage Undistorter::Depth(const sdk::DepthImage& depth) const {
  const auto m = maps();
  return Remap(depth, distorted_, m->x, m->y, CV_32F, cv::INTER_NEAREST, cv::BORDER_CONSTANT);
}

sdk::LabelImage Undistorter::Labels(const sdk::LabelImage& labels) const {
  const auto m = maps();
  return Remap(labels, distorted_, m->x, m->y, CV_32S, cv::INTER_NEAREST, cv::BORDER_CONSTANT);
}

}  // namespace ccgs::io
