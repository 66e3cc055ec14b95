// Rotating view-dependent colour: when Gaussians turn by R, their spherical-harmonic coefficients
// must turn too (colour seen from d afterwards = colour seen from R^T d before). Used by object
// rotation edits and by exporters that change axes (glTF's +Y up). Real SH basis and ordering of
// the 3DGS / KHR_gaussian_splatting convention (per degree l, m = -l..l).
#pragma once

#include <array>
#include <vector>

namespace ccgs::scene {

// Values of the real SH basis of degrees 1..3 (15 functions, degree-major, m = -l..l) at the unit
// direction (x, y, z), with the constants 3DGS renderers use.
std::array<double, 15> ShBasis123(double x, double y, double z);

class ShRotation {
 public:
  // `rotation` is a row-major 3x3 rotation matrix; `degree` the field's SH degree (0..3).
  ShRotation(const std::array<double, 9>& rotation, int degree);

  // Rotates one Gaussian's coefficients in place: [ShCoefficientCount(degree) * 3], coefficient-major,
  // RGB innermost (coefficient 0, the DC term, is unchanged).
  void Apply(float* coefficients) const;

  // The (2l+1) x (2l+1) row-major matrix X for degree l: new c_k = sum_m X[k][m] c_m.
  const std::vector<double>& matrix(int l) const { return matrices_[l - 1]; }
  // True when every matrix is diagonal (±1 for axis flips): Apply then only changes signs.
  bool diagonal() const { return diagonal_; }

 private:
  int degree_;
  bool diagonal_ = true;
  std::array<float, 16> signs_{};  // per coefficient, when diagonal
  std::array<std::vector<double>, 3> matrices_;
};

// Row-major 3x3 matrix of the unit quaternion (w, x, y, z); normalises the quaternion first.
std::array<double, 9> QuaternionToMatrix(const std::array<double, 4>& wxyz);
// Hamilton product a * b of (w, x, y, z) quaternions.
std::array<double, 4> QuaternionMultiply(const std::array<double, 4>& a, const std::array<double, 4>& b);

}  // namespace ccgs::scene
