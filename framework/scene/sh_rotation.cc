#include "framework/scene/sh_rotation.h"

#include <Eigen/Dense>
#include <cmath>

#include "framework/core/check.h"

namespace ccgs::scene {

std::array<double, 15> ShBasis123(double x, double y, double z) {
  constexpr double kC1 = 0.4886025119029199;
  constexpr double kC2[5] = {1.0925484305920792, -1.0925484305920792, 0.31539156525252005,
                             -1.0925484305920792, 0.5462742152960396};
  constexpr double kC3[7] = {-0.5900435899266435, 2.890611442640554, -0.4570457994644658,
                             0.3731763325901154,  -0.4570457994644658, 1.445305721320277,
                             -0.5900435899266435};
  const double xx = x * x, yy = y * y, zz = z * z;
  return {-kC1 * y,
          kC1 * z,
          -kC1 * x,
          kC2[0] * x * y,
          kC2[1] * y * z,
          kC2[2] * (2 * zz - xx - yy),
          kC2[3] * x * z,
          kC2[4] * (xx - yy),
          kC3[0] * y * (3 * xx - yy),
          kC3[1] * x * y * z,
          kC3[2] * y * (4 * zz - xx - yy),
          kC3[3] * z * (2 * zz - 3 * xx - 3 * yy),
          kC3[4] * x * (4 * zz - xx - yy),
          kC3[5] * z * (xx - yy),
          kC3[6] * x * (xx - 3 * yy)};
}

ShRotation::ShRotation(const std::array<double, 9>& rotation, int degree) : degree_(degree) {
  CCGS_CHECK(degree >= 0 && degree <= 3, "ShRotation: SH degree " << degree << " is not in 0..3");
  if (degree == 0) return;
  // Fit X per degree from the basis at well-spread directions: Y(R^T d) = X^T Y(d) holds exactly
  // because each degree's span is closed under rotation, so least squares recovers it; with rows
  // A = Y(d_i), B = Y(R^T d_i), the solution X of A X = B gives c' = X c.
  constexpr int kDirections = 64;
  Eigen::MatrixXd a(kDirections, 15), b(kDirections, 15);
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < kDirections; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / kDirections;
    const double r = std::sqrt(1.0 - z * z);
    const double x = r * std::cos(golden * i), y = r * std::sin(golden * i);
    // R^T d
    const double rx = rotation[0] * x + rotation[3] * y + rotation[6] * z;
    const double ry = rotation[1] * x + rotation[4] * y + rotation[7] * z;
    const double rz = rotation[2] * x + rotation[5] * y + rotation[8] * z;
    const auto ya = ShBasis123(x, y, z), yb = ShBasis123(rx, ry, rz);
    for (int k = 0; k < 15; ++k) {
      a(i, k) = ya[k];
      b(i, k) = yb[k];
    }
  }
  for (int l = 1; l <= degree; ++l) {
    const int first = l * l - 1, n = 2 * l + 1;
    const Eigen::MatrixXd al = a.middleCols(first, n), bl = b.middleCols(first, n);
    const Eigen::MatrixXd x = al.colPivHouseholderQr().solve(bl);  // A X = B
    auto& m = matrices_[l - 1];
    m.resize(n * n);
    for (int k = 0; k < n; ++k) {
      for (int j = 0; j < n; ++j) {
        double v = x(k, j);
        // Snap round-off so axis flips stay exact sign changes.
        if (std::abs(v) < 1e-12) v = 0;
        if (std::abs(std::abs(v) - 1.0) < 1e-12) v = v > 0 ? 1.0 : -1.0;
        m[k * n + j] = v;
        if (k != j && v != 0) diagonal_ = false;
      }
      signs_[l * l + k] = static_cast<float>(m[k * n + k]);
    }
  }
}

void ShRotation::Apply(float* coefficients) const {
  if (diagonal_) {
    const int k = (degree_ + 1) * (degree_ + 1);
    for (int j = 1; j < k; ++j) {
      for (int c = 0; c < 3; ++c) coefficients[j * 3 + c] *= signs_[j];
    }
    return;
  }
  float scratch[7 * 3];
  for (int l = 1; l <= degree_; ++l) {
    const int first = l * l, n = 2 * l + 1;  // coefficient index of (l, -l), DC is 0
    const auto& m = matrices_[l - 1];
    float* block = coefficients + first * 3;
    for (int k = 0; k < n; ++k) {
      double r = 0, g = 0, b = 0;
      for (int j = 0; j < n; ++j) {
        const double w = m[k * n + j];
        r += w * block[j * 3 + 0];
        g += w * block[j * 3 + 1];
        b += w * block[j * 3 + 2];
      }
      scratch[k * 3 + 0] = static_cast<float>(r);
      scratch[k * 3 + 1] = static_cast<float>(g);
      scratch[k * 3 + 2] = static_cast<float>(b);
    }
    std::copy(scratch, scratch + n * 3, block);
  }
}

std::array<double, 9> QuaternionToMatrix(const std::array<double, 4>& q) {
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  CCGS_CHECK(norm > 0, "rotation quaternion is zero");
  const double w = q[0] / norm, x = q[1] / norm, y = q[2] / norm, z = q[3] / norm;
  return {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
          2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
          2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
}

std::array<double, 4> QuaternionMultiply(const std::array<double, 4>& a, const std::array<double, 4>& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
          a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
          a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}

}  // namespace ccgs::scene
