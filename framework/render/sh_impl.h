// Real spherical harmonics up to degree 3 as 3DGS evaluates them (same constants and sign
// conventions), forward and backward, one body for CPU and CUDA. Coefficients are [K, 3]:
// coefficient-major, RGB innermost, as in sdk::GaussianField. Colour = max(0, sum_k b_k c_k + 0.5).
#pragma once

#include "framework/render/math_impl.h"

namespace ccgs::render {

inline constexpr double kShC0 = 0.28209479177387814;

// Basis values b[0 .. (degree+1)^2) at the unit direction d and, when db is not null, their
// derivatives w.r.t. d's components (db[k] = d b_k / d(x, y, z)).
template <typename T>
CCGS_INLINE void ShBasis(int degree, const Vec3<T>& d, T* b, Vec3<T>* db) {
  const T C0 = T(0.28209479177387814);
  const T C1 = T(0.4886025119029199);
  const T C2_0 = T(1.0925484305920792), C2_1 = T(-1.0925484305920792), C2_2 = T(0.31539156525252005),
          C2_3 = T(-1.0925484305920792), C2_4 = T(0.5462742152960396);
  const T C3_0 = T(-0.5900435899266435), C3_1 = T(2.890611442640554), C3_2 = T(-0.4570457994644658),
          C3_3 = T(0.3731763325901154), C3_4 = T(-0.4570457994644658), C3_5 = T(1.445305721320277),
          C3_6 = T(-0.5900435899266435);
  const T x = d.x, y = d.y, z = d.z;
  const T zero = T(0);
  b[0] = C0;
  if (db) db[0] = {zero, zero, zero};
  if (degree < 1) return;
  b[1] = -C1 * y;
  b[2] = C1 * z;
  b[3] = -C1 * x;
  if (db) {
    db[1] = {zero, -C1, zero};
    db[2] = {zero, zero, C1};
    db[3] = {-C1, zero, zero};
  }
  if (degree < 2) return;
  const T xx = x * x, yy = y * y, zz = z * z, xy = x * y, yz = y * z, xz = x * z;
  b[4] = C2_0 * xy;
  b[5] = C2_1 * yz;
  b[6] = C2_2 * (T(2) * zz - xx - yy);
  b[7] = C2_3 * xz;
  b[8] = C2_4 * (xx - yy);
  if (db) {
    db[4] = {C2_0 * y, C2_0 * x, zero};
    db[5] = {zero, C2_1 * z, C2_1 * y};
    db[6] = {T(-2) * C2_2 * x, T(-2) * C2_2 * y, T(4) * C2_2 * z};
    db[7] = {C2_3 * z, zero, C2_3 * x};
    db[8] = {T(2) * C2_4 * x, T(-2) * C2_4 * y, zero};
  }
  if (degree < 3) return;
  b[9] = C3_0 * y * (T(3) * xx - yy);
  b[10] = C3_1 * xy * z;
  b[11] = C3_2 * y * (T(4) * zz - xx - yy);
  b[12] = C3_3 * z * (T(2) * zz - T(3) * xx - T(3) * yy);
  b[13] = C3_4 * x * (T(4) * zz - xx - yy);
  b[14] = C3_5 * z * (xx - yy);
  b[15] = C3_6 * x * (xx - T(3) * yy);
  if (db) {
    db[9] = {C3_0 * T(6) * xy, C3_0 * (T(3) * xx - T(3) * yy), zero};
    db[10] = {C3_1 * yz, C3_1 * xz, C3_1 * xy};
    db[11] = {C3_2 * T(-2) * xy, C3_2 * (T(4) * zz - xx - T(3) * yy), C3_2 * T(8) * yz};
    db[12] = {C3_3 * T(-6) * xz, C3_3 * T(-6) * yz, C3_3 * (T(6) * zz - T(3) * xx - T(3) * yy)};
    db[13] = {C3_4 * (T(4) * zz - T(3) * xx - yy), C3_4 * T(-2) * xy, C3_4 * T(8) * xz};
    db[14] = {C3_5 * T(2) * xz, C3_5 * T(-2) * yz, C3_5 * (xx - yy)};
    db[15] = {C3_6 * (T(3) * xx - T(3) * yy), C3_6 * T(-6) * xy, zero};
  }
}

// View-dependent colour of one Gaussian: coefs [K, 3] (K >= (degree+1)^2), view direction
// `dir` = mean - camera centre (any length). Writes color[3] (clamped at 0).
template <typename T>
CCGS_INLINE void ShColor(int degree, const T* coefs, const Vec3<T>& dir, T* color) {
  T b[16];
  const T len = Sqrt(Dot(dir, dir));
  const T inv = len > T(0) ? T(1) / len : T(0);
  ShBasis<T>(degree, inv * dir, b, nullptr);
  const int k_count = (degree + 1) * (degree + 1);
  for (int c = 0; c < 3; ++c) {
    T sum = T(0.5);
    for (int k = 0; k < k_count; ++k) sum += b[k] * coefs[k * 3 + c];
    color[c] = Max(sum, T(0));
  }
}

// Backward of ShColor. v_color[3] is the gradient w.r.t. the clamped colour; the clamp is
// re-derived from the coefficients. Writes v_coefs [(degree+1)^2, 3] (overwrites) and, when
// v_dir is not null, adds the gradient w.r.t. the unnormalised direction to *v_dir.
template <typename T>
CCGS_INLINE void ShColorBackward(int degree, const T* coefs, const Vec3<T>& dir, const T* v_color,
                                 T* v_coefs, Vec3<T>* v_dir) {
  T b[16];
  Vec3<T> db[16];
  const T len = Sqrt(Dot(dir, dir));
  const T inv = len > T(0) ? T(1) / len : T(0);
  const Vec3<T> d = inv * dir;
  ShBasis<T>(degree, d, b, v_dir ? db : nullptr);
  const int k_count = (degree + 1) * (degree + 1);
  T v_raw[3];
  for (int c = 0; c < 3; ++c) {
    T sum = T(0.5);
    for (int k = 0; k < k_count; ++k) sum += b[k] * coefs[k * 3 + c];
    v_raw[c] = sum < T(0) ? T(0) : v_color[c];
  }
  for (int k = 0; k < k_count; ++k)
    for (int c = 0; c < 3; ++c) v_coefs[k * 3 + c] = b[k] * v_raw[c];
  if (!v_dir || degree < 1 || len <= T(0)) return;
  Vec3<T> v_d = {T(0), T(0), T(0)};
  for (int k = 1; k < k_count; ++k) {
    const T g = v_raw[0] * coefs[k * 3] + v_raw[1] * coefs[k * 3 + 1] + v_raw[2] * coefs[k * 3 + 2];
    v_d = v_d + g * db[k];
  }
  // d = dir / |dir|: dd/ddir = (I - d d^T) / |dir|.
  *v_dir = *v_dir + inv * (v_d - Dot(v_d, d) * d);
}

}  // namespace ccgs::render
