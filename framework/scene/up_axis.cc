#include "framework/scene/up_axis.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <vector>

#include "framework/core/check.h"

namespace ccgs::scene {
namespace {

constexpr double kPi = 3.14159265358979323846;

double Dot(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3d Cross(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double Norm(const Vec3d& a) { return std::sqrt(Dot(a, a)); }
Vec3d Normalised(const Vec3d& a) {
  const double n = Norm(a);
  return {a[0] / n, a[1] / n, a[2] / n};
}
double AngleDegrees(const Vec3d& a, const Vec3d& b) {
  return std::acos(std::clamp(Dot(a, b) / (Norm(a) * Norm(b)), -1.0, 1.0)) * 180.0 / kPi;
}

// The unit eigenvector of the smallest eigenvalue of a symmetric 3x3 matrix (cyclic Jacobi).
Vec3d SmallestEigenvector(Mat3d a) {
  Mat3d v = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (int sweep = 0; sweep < 50; ++sweep) {
    const double off = a[1] * a[1] + a[2] * a[2] + a[5] * a[5];
    if (off < 1e-30) break;
    for (const auto [p, q] : {std::pair{0, 1}, std::pair{0, 2}, std::pair{1, 2}}) {
      const double apq = a[p * 3 + q];
      if (std::abs(apq) < 1e-300) continue;
      const double theta = (a[q * 3 + q] - a[p * 3 + p]) / (2 * apq);
      const double t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
      const double c = 1 / std::sqrt(t * t + 1), s = t * c;
      for (int k = 0; k < 3; ++k) {  // A <- A J
        const double akp = a[k * 3 + p], akq = a[k * 3 + q];
        a[k * 3 + p] = c * akp - s * akq;
        a[k * 3 + q] = s * akp + c * akq;
      }
      for (int k = 0; k < 3; ++k) {  // A <- J^T A
        const double apk = a[p * 3 + k], aqk = a[q * 3 + k];
        a[p * 3 + k] = c * apk - s * aqk;
        a[q * 3 + k] = s * apk + c * aqk;
      }
      for (int k = 0; k < 3; ++k) {  // V <- V J
        const double vkp = v[k * 3 + p], vkq = v[k * 3 + q];
        v[k * 3 + p] = c * vkp - s * vkq;
        v[k * 3 + q] = s * vkp + c * vkq;
      }
    }
  }
  int best = 0;
  for (int i = 1; i < 3; ++i) {
    if (a[i * 3 + i] < a[best * 3 + best]) best = i;
  }
  return Normalised({v[best], v[3 + best], v[6 + best]});
}

// The axis within `degrees` of `up`, else `up`.
Vec3d Snap(const Vec3d& up, double degrees) {
  for (int axis = 0; axis < 3; ++axis) {
    for (const double sign : {1.0, -1.0}) {
      Vec3d e = {0, 0, 0};
      e[axis] = sign;
      if (AngleDegrees(up, e) <= degrees) return e;
    }
  }
  return up;
}

}  // namespace

std::string UpAxis::Name() const {
  static const char* kAxes = "xyz";
  for (int axis = 0; axis < 3; ++axis) {
    const int others = (axis + 1) % 3, last = (axis + 2) % 3;
    if (up[others] == 0 && up[last] == 0 && std::abs(up[axis]) == 1) {
      return std::string(up[axis] > 0 ? "+" : "-") + kAxes[axis];
    }
  }
  char text[96];
  std::snprintf(text, sizeof text, "%.6f,%.6f,%.6f", up[0], up[1], up[2]);
  return text;
}

Vec3d ParseUpAxis(const std::string& text, const std::string& what) {
  std::string t = text;
  std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const std::string usage = " (expected +x, -x, +y, -y, +z, -z or three components x,y,z)";
  if (t.size() == 1 || (t.size() == 2 && (t[0] == '+' || t[0] == '-'))) {
    const char axis = t.back();
    CCGS_CHECK_INPUT(axis == 'x' || axis == 'y' || axis == 'z', what << ": '" << text << "' is not an axis" << usage);
    Vec3d up = {0, 0, 0};
    up[axis - 'x'] = t[0] == '-' ? -1.0 : 1.0;
    return up;
  }
  Vec3d up;
  std::stringstream in(t);
  std::string part;
  int n = 0;
  while (std::getline(in, part, ',')) {
    CCGS_CHECK_INPUT(n < 3, what << ": '" << text << "' has more than three components" << usage);
    std::size_t used = 0;
    double value = 0;
    try {
      value = std::stod(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    CCGS_CHECK_INPUT(used == part.size() && used > 0 && std::isfinite(value),
                     what << ": '" << part << "' in '" << text << "' is not a number" << usage);
    up[n++] = value;
  }
  CCGS_CHECK_INPUT(n == 3, what << ": '" << text << "' is not an axis" << usage);
  CCGS_CHECK_INPUT(Norm(up) > 1e-9, what << ": '" << text << "' is the zero vector; an up axis needs a direction");
  return Normalised(up);
}

void UpEstimateOptions::Check() const {
  CCGS_CHECK_INPUT(snap_degrees >= 0 && snap_degrees < 45, "up estimate: snap_degrees must be in [0, 45), got " << snap_degrees);
  CCGS_CHECK_INPUT(plane_max_degrees > 0 && plane_max_degrees < 90,
                   "up estimate: plane_max_degrees must be in (0, 90), got " << plane_max_degrees);
  CCGS_CHECK_INPUT(plane_tolerance > 0 && plane_tolerance < 1, "up estimate: plane_tolerance must be in (0, 1), got " << plane_tolerance);
  CCGS_CHECK_INPUT(plane_min_fraction > 0 && plane_min_fraction <= 1,
                   "up estimate: plane_min_fraction must be in (0, 1], got " << plane_min_fraction);
  CCGS_CHECK_INPUT(plane_trials > 0, "up estimate: plane_trials must be > 0, got " << plane_trials);
  CCGS_CHECK_INPUT(max_samples >= 3, "up estimate: max_samples must be >= 3, got " << max_samples);
}

UpEstimate EstimateUpAxis(std::span<const sdk::Camera> cameras, std::span<const float> points_xyz,
                          const UpEstimateOptions& options) {
  options.Check();
  UpEstimate out;
  Vec3d sum = {0, 0, 0};
  std::vector<Vec3d> ups;
  for (const sdk::Camera& camera : cameras) {
    // The camera's -y axis in the world: minus the second column of the rotation.
    const auto& m = camera.cam_to_world;
    const Vec3d up = {-m[1], -m[5], -m[9]};
    const double n = Norm(up);
    if (!(n > 0) || !std::isfinite(n)) continue;
    ups.push_back({up[0] / n, up[1] / n, up[2] / n});
    for (int a = 0; a < 3; ++a) sum[a] += ups.back()[a];
  }
  // Cameras whose ups cancel out (a rig turning about its view axis) say nothing about up.
  if (ups.empty() || Norm(sum) < 0.5 * static_cast<double>(ups.size())) return out;
  out.camera_up = Normalised(sum);
  for (const Vec3d& up : ups) out.camera_spread_degrees += AngleDegrees(up, out.camera_up);
  out.camera_spread_degrees /= static_cast<double>(ups.size());
  out.axis.up = out.camera_up;
  out.axis.source = "cameras";

  // The dominant plane whose normal is near the cameras' up: the floor in a room.
  const std::size_t n = points_xyz.size() / 3;
  if (n >= 3) {
    const std::size_t step = std::max<std::size_t>(1, n / options.max_samples);
    std::vector<Vec3d> points;
    for (std::size_t i = 0; i < n; i += step) {
      const float* p = &points_xyz[i * 3];
      if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])) points.push_back({p[0], p[1], p[2]});
    }
    Vec3d lo = {1e300, 1e300, 1e300}, hi = {-1e300, -1e300, -1e300};
    for (const Vec3d& p : points) {
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
    }
    const double tolerance = options.plane_tolerance * Norm({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
    std::mt19937 random(12345);
    std::size_t best_count = 0;
    Vec3d best_normal = {0, 0, 0}, best_point = {0, 0, 0};
    if (points.size() >= 3 && tolerance > 0) {
      std::uniform_int_distribution<std::size_t> pick(0, points.size() - 1);
      const double max_cos = std::cos(options.plane_max_degrees * kPi / 180.0);
      for (int trial = 0; trial < options.plane_trials; ++trial) {
        const Vec3d& a = points[pick(random)];
        const Vec3d& b = points[pick(random)];
        const Vec3d& c = points[pick(random)];
        Vec3d normal = Cross({b[0] - a[0], b[1] - a[1], b[2] - a[2]}, {c[0] - a[0], c[1] - a[1], c[2] - a[2]});
        if (!(Norm(normal) > 1e-12)) continue;
        normal = Normalised(normal);
        if (std::abs(Dot(normal, out.camera_up)) < max_cos) continue;
        std::size_t count = 0;
        for (const Vec3d& p : points) {
          if (std::abs(Dot(normal, {p[0] - a[0], p[1] - a[1], p[2] - a[2]})) < tolerance) ++count;
        }
        if (count > best_count) best_count = count, best_normal = normal, best_point = a;
      }
    }
    if (best_count >= 3) {
      // Least-squares normal of the plane's inliers (the smallest principal axis), refitted with a
      // tighter band each time so points just off the plane (a wall's foot) stop pulling it.
      Vec3d normal = best_normal, centre = best_point;
      std::size_t inlier_count = 0;
      double band = tolerance;
      for (int pass = 0; pass < 3; ++pass, band *= 0.5) {
        Vec3d mean = {0, 0, 0};
        std::vector<const Vec3d*> inliers;
        for (const Vec3d& p : points) {
          if (std::abs(Dot(normal, {p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]})) < band) {
            inliers.push_back(&p);
            for (int a = 0; a < 3; ++a) mean[a] += p[a];
          }
        }
        if (inliers.size() < 3) break;
        for (int a = 0; a < 3; ++a) mean[a] /= static_cast<double>(inliers.size());
        Mat3d cov = {0, 0, 0, 0, 0, 0, 0, 0, 0};
        for (const Vec3d* p : inliers) {
          const Vec3d d = {(*p)[0] - mean[0], (*p)[1] - mean[1], (*p)[2] - mean[2]};
          for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) cov[r * 3 + c] += d[r] * d[c];
          }
        }
        normal = SmallestEigenvector(cov);
        centre = mean;
        if (pass == 0) inlier_count = inliers.size();  // the plane's share, at the RANSAC band
      }
      if (Dot(normal, out.camera_up) < 0) normal = {-normal[0], -normal[1], -normal[2]};
      out.plane_normal = normal;
      out.plane_angle_degrees = AngleDegrees(normal, out.camera_up);
      out.plane_fraction = static_cast<double>(inlier_count) / static_cast<double>(points.size());
      if (out.plane_fraction >= options.plane_min_fraction && out.plane_angle_degrees <= options.plane_max_degrees) {
        out.plane_used = true;
        out.axis.up = normal;
        out.axis.source = "cameras+plane";
      }
    }
  }
  out.axis.up = Snap(out.axis.up, options.snap_degrees);
  return out;
}

Mat3d RotationToYUp(const Vec3d& up_in) {
  const Vec3d up = Normalised(up_in);
  const Vec3d y = {0, 1, 0};
  const double c = Dot(up, y);
  if (c < -1 + 1e-12) return {1, 0, 0, 0, -1, 0, 0, 0, -1};  // half turn about x
  // Rodrigues for the turn from `up` to y: R = I + [v]x + [v]x^2 / (1 + c), v = up x y.
  const Vec3d v = Cross(up, y);
  const Mat3d k = {0, -v[2], v[1], v[2], 0, -v[0], -v[1], v[0], 0};
  Mat3d r = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double kk = 0;
      for (int m = 0; m < 3; ++m) kk += k[i * 3 + m] * k[m * 3 + j];
      r[i * 3 + j] += k[i * 3 + j] + kk / (1 + c);
      if (std::abs(r[i * 3 + j]) < 1e-15) r[i * 3 + j] = 0;
    }
  }
  return r;
}

}  // namespace ccgs::scene
