// Per-Gaussian projection maths shared by the CPU and CUDA back ends: quaternion -> rotation,
// 3D covariance from scale and rotation, EWA projection to a 2D conic with the low-pass filter,
// the 3-sigma screen radius and tile rectangle, and the backward (vector-Jacobian) of each.
#pragma once

#include "framework/render/math_impl.h"

namespace ccgs::render {

// The camera as kernels see it (plain values, no std types).
template <typename T>
struct CameraView {
  Mat3<T> R;     // world-to-camera rotation
  Vec3<T> t;     // world-to-camera translation
  Vec3<T> position;  // camera centre in world coordinates
  T fx, fy, cx, cy;
  int width, height;
  T near_plane, far_plane;
};

// Rotation matrix of the quaternion q = (w, x, y, z) after normalisation.
template <typename T>
CCGS_INLINE Mat3<T> QuatToRotation(const Vec4<T>& q) {
  const T n = Sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  const T inv = n > T(0) ? T(1) / n : T(0);
  const T w = q.w * inv, x = q.x * inv, y = q.y * inv, z = q.z * inv;
  Mat3<T> r;
  r.m[0][0] = T(1) - T(2) * (y * y + z * z);
  r.m[0][1] = T(2) * (x * y - w * z);
  r.m[0][2] = T(2) * (x * z + w * y);
  r.m[1][0] = T(2) * (x * y + w * z);
  r.m[1][1] = T(1) - T(2) * (x * x + z * z);
  r.m[1][2] = T(2) * (y * z - w * x);
  r.m[2][0] = T(2) * (x * z - w * y);
  r.m[2][1] = T(2) * (y * z + w * x);
  r.m[2][2] = T(1) - T(2) * (x * x + y * y);
  return r;
}

// Gradient w.r.t. the unnormalised quaternion q given the gradient v_R w.r.t. QuatToRotation(q).
template <typename T>
CCGS_INLINE Vec4<T> QuatToRotationBackward(const Vec4<T>& q, const Mat3<T>& v) {
  const T n = Sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  const T inv = n > T(0) ? T(1) / n : T(0);
  const T w = q.w * inv, x = q.x * inv, y = q.y * inv, z = q.z * inv;
  const auto& g = v.m;
  Vec4<T> vn;
  vn.w = T(2) * (z * (g[1][0] - g[0][1]) + y * (g[0][2] - g[2][0]) + x * (g[2][1] - g[1][2]));
  vn.x = T(2) * (y * (g[0][1] + g[1][0]) + z * (g[0][2] + g[2][0]) + w * (g[2][1] - g[1][2])) -
         T(4) * x * (g[1][1] + g[2][2]);
  vn.y = T(2) * (x * (g[0][1] + g[1][0]) + w * (g[0][2] - g[2][0]) + z * (g[1][2] + g[2][1])) -
         T(4) * y * (g[0][0] + g[2][2]);
  vn.z = T(2) * (w * (g[1][0] - g[0][1]) + x * (g[0][2] + g[2][0]) + y * (g[1][2] + g[2][1])) -
         T(4) * z * (g[0][0] + g[1][1]);
  // Through the normalisation qn = q / |q|: v_q = (v_qn - qn (qn . v_qn)) / |q|.
  const T d = vn.w * w + vn.x * x + vn.y * y + vn.z * z;
  return {(vn.w - d * w) * inv, (vn.x - d * x) * inv, (vn.y - d * y) * inv, (vn.z - d * z) * inv};
}

// Sigma = (R S)(R S)^T with S = diag(exp(log_scale)).
template <typename T>
CCGS_INLINE Mat3<T> Covariance3d(const Vec3<T>& log_scale, const Vec4<T>& q) {
  const Mat3<T> r = QuatToRotation(q);
  const T s[3] = {Exp(log_scale.x), Exp(log_scale.y), Exp(log_scale.z)};
  Mat3<T> m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m.m[i][j] = r.m[i][j] * s[j];
  return MatMulT(m, m);
}

// Backward of Covariance3d: v_cov is the (symmetric) gradient w.r.t. Sigma's nine entries.
template <typename T>
CCGS_INLINE void Covariance3dBackward(const Vec3<T>& log_scale, const Vec4<T>& q, const Mat3<T>& v_cov,
                                      Vec3<T>* v_log_scale, Vec4<T>* v_q) {
  const Mat3<T> r = QuatToRotation(q);
  const T s[3] = {Exp(log_scale.x), Exp(log_scale.y), Exp(log_scale.z)};
  Mat3<T> m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m.m[i][j] = r.m[i][j] * s[j];
  // Sigma = M M^T: v_M = (v_cov + v_cov^T) M.
  Mat3<T> sym;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) sym.m[i][j] = v_cov.m[i][j] + v_cov.m[j][i];
  const Mat3<T> v_m = MatMul(sym, m);
  // M = R diag(s).
  Mat3<T> v_r;
  T v_s[3] = {T(0), T(0), T(0)};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      v_r.m[i][j] = v_m.m[i][j] * s[j];
      v_s[j] += v_m.m[i][j] * r.m[i][j];
    }
  *v_log_scale = {v_s[0] * s[0], v_s[1] * s[1], v_s[2] * s[2]};
  *v_q = QuatToRotationBackward(q, v_r);
}

// One Gaussian's footprint on screen.
template <typename T>
struct Projected {
  Vec2<T> mean2d;  // pixels
  Sym2<T> conic;   // inverse of the low-passed 2D covariance
  T depth;         // camera z
  int radius;      // 3-sigma radius in pixels
  int tile_min_x, tile_min_y, tile_max_x, tile_max_y;  // tile rectangle [min, max)
};

// The tile rectangle a 2D disc of `radius` around `mean2d` overlaps (3DGS's getRect). Clamped in
// floating point before the conversion, so far-off centres cannot overflow an int.
template <typename T>
CCGS_INLINE void TileRect(const Vec2<T>& mean2d, int radius, int tiles_x, int tiles_y, int tile_size,
                          int* min_x, int* min_y, int* max_x, int* max_y) {
  const T r = T(radius);
  const T ts = T(tile_size);
  const T tx = T(tiles_x), ty = T(tiles_y);
  *min_x = static_cast<int>(Min(tx, Max(T(0), (mean2d.x - r) / ts)));
  *min_y = static_cast<int>(Min(ty, Max(T(0), (mean2d.y - r) / ts)));
  *max_x = static_cast<int>(Min(tx, Max(T(0), (mean2d.x + r + ts - T(1)) / ts)));
  *max_y = static_cast<int>(Min(ty, Max(T(0), (mean2d.y + r + ts - T(1)) / ts)));
}

// Clamp of the Jacobian's x/z, y/z to a little beyond the field of view (as 3DGS and gsplat do,
// so Gaussians far outside the view do not get huge, unstable footprints).
template <typename T>
CCGS_INLINE void JacobianLimits(const CameraView<T>& cam, T* lim_x_neg, T* lim_x_pos, T* lim_y_neg,
                                T* lim_y_pos) {
  const T tan_fovx = T(0.5) * T(cam.width) / cam.fx;
  const T tan_fovy = T(0.5) * T(cam.height) / cam.fy;
  *lim_x_pos = (T(cam.width) - cam.cx) / cam.fx + T(0.3) * tan_fovx;
  *lim_x_neg = cam.cx / cam.fx + T(0.3) * tan_fovx;
  *lim_y_pos = (T(cam.height) - cam.cy) / cam.fy + T(0.3) * tan_fovy;
  *lim_y_neg = cam.cy / cam.fy + T(0.3) * tan_fovy;
}

// EWA projection of a Gaussian (world mean, world covariance). Returns false when it is not drawn
// (behind the near plane, beyond the far plane, degenerate, or overlapping no tile).
template <typename T>
CCGS_INLINE bool ProjectGaussian(const CameraView<T>& cam, const Vec3<T>& mean, const Mat3<T>& cov3d,
                                 T low_pass, int tiles_x, int tiles_y, int tile_size, Projected<T>* out) {
  const Vec3<T> p = MatVec(cam.R, mean) + cam.t;
  if (!(p.z >= cam.near_plane) || p.z > cam.far_plane) return false;
  T lxn, lxp, lyn, lyp;
  JacobianLimits(cam, &lxn, &lxp, &lyn, &lyp);
  const T rz = T(1) / p.z;
  const T tx = p.z * Min(lxp, Max(-lxn, p.x * rz));
  const T ty = p.z * Min(lyp, Max(-lyn, p.y * rz));
  // J (2x3) = [[fx/z, 0, -fx tx/z^2], [0, fy/z, -fy ty/z^2]].
  const T j00 = cam.fx * rz, j02 = -cam.fx * tx * rz * rz;
  const T j11 = cam.fy * rz, j12 = -cam.fy * ty * rz * rz;
  const Mat3<T> c = MatMulT(MatMul(cam.R, cov3d), cam.R);  // R Sigma R^T
  // cov2d = J C J^T with J's zero entries expanded by hand.
  const T a = j00 * (j00 * c.m[0][0] + j02 * c.m[2][0]) + j02 * (j00 * c.m[0][2] + j02 * c.m[2][2]) + low_pass;
  const T b = j00 * (j11 * c.m[0][1] + j12 * c.m[0][2]) + j02 * (j11 * c.m[2][1] + j12 * c.m[2][2]);
  const T cc = j11 * (j11 * c.m[1][1] + j12 * c.m[2][1]) + j12 * (j11 * c.m[1][2] + j12 * c.m[2][2]) + low_pass;
  const T det = a * cc - b * b;
  if (!(det > T(0))) return false;
  const T inv_det = T(1) / det;
  out->conic = {cc * inv_det, -b * inv_det, a * inv_det};
  out->mean2d = {cam.fx * p.x * rz + cam.cx, cam.fy * p.y * rz + cam.cy};
  out->depth = p.z;
  const T mid = T(0.5) * (a + cc);
  const T lambda = mid + Sqrt(Max(T(0.1), mid * mid - det));
  out->radius = static_cast<int>(Min(T(1 << 24), Ceil(T(3) * Sqrt(lambda))));  // no int overflow
  TileRect(out->mean2d, out->radius, tiles_x, tiles_y, tile_size, &out->tile_min_x, &out->tile_min_y,
           &out->tile_max_x, &out->tile_max_y);
  return (out->tile_max_x - out->tile_min_x) * (out->tile_max_y - out->tile_min_y) > 0;
}

// Backward of ProjectGaussian for a drawn Gaussian: given the gradients w.r.t. mean2d, the stored
// conic (a, b, c) and the depth, adds the gradient w.r.t. the world mean to *v_mean and writes
// the gradient w.r.t. the world covariance to *v_cov3d.
template <typename T>
CCGS_INLINE void ProjectGaussianBackward(const CameraView<T>& cam, const Vec3<T>& mean, const Mat3<T>& cov3d,
                                         T low_pass, const Vec2<T>& v_mean2d, const Sym2<T>& v_conic,
                                         T v_depth, Vec3<T>* v_mean, Mat3<T>* v_cov3d) {
  const Vec3<T> p = MatVec(cam.R, mean) + cam.t;
  T lxn, lxp, lyn, lyp;
  JacobianLimits(cam, &lxn, &lxp, &lyn, &lyp);
  const T rz = T(1) / p.z, rz2 = rz * rz, rz3 = rz2 * rz;
  const T ux = p.x * rz, uy = p.y * rz;
  const bool clamp_x = ux > lxp || ux < -lxn;
  const bool clamp_y = uy > lyp || uy < -lyn;
  const T tx = p.z * Min(lxp, Max(-lxn, ux));
  const T ty = p.z * Min(lyp, Max(-lyn, uy));
  // J as a 3x3 with a zero last row, to reuse the 3x3 helpers.
  Mat3<T> j = Zero3<T>();
  j.m[0][0] = cam.fx * rz;
  j.m[0][2] = -cam.fx * tx * rz2;
  j.m[1][1] = cam.fy * rz;
  j.m[1][2] = -cam.fy * ty * rz2;
  const Mat3<T> c = MatMulT(MatMul(cam.R, cov3d), cam.R);
  const Mat3<T> jc = MatMul(j, c);
  const T a = jc.m[0][0] * j.m[0][0] + jc.m[0][1] * j.m[0][1] + jc.m[0][2] * j.m[0][2] + low_pass;
  const T b = jc.m[0][0] * j.m[1][0] + jc.m[0][1] * j.m[1][1] + jc.m[0][2] * j.m[1][2];
  const T cc = jc.m[1][0] * j.m[1][0] + jc.m[1][1] * j.m[1][1] + jc.m[1][2] * j.m[1][2] + low_pass;
  const T inv_det = T(1) / (a * cc - b * b);
  // Q = Sigma2^-1; the stored b enters the blend as b dx dy, i.e. twice through a symmetric matrix.
  const T qa = cc * inv_det, qb = -b * inv_det, qc = a * inv_det;
  const T ga = v_conic.a, gb = T(0.5) * v_conic.b, gc = v_conic.c;
  // G_Sigma2 = -Q G_Q Q.
  const T t00 = qa * ga + qb * gb, t01 = qa * gb + qb * gc;
  const T t10 = qb * ga + qc * gb, t11 = qb * gb + qc * gc;
  Mat3<T> g2 = Zero3<T>();
  g2.m[0][0] = -(t00 * qa + t01 * qb);
  g2.m[0][1] = -(t00 * qb + t01 * qc);
  g2.m[1][0] = -(t10 * qa + t11 * qb);
  g2.m[1][1] = -(t10 * qb + t11 * qc);
  // Sigma2 = J C J^T: G_C = J^T G2 J, G_J = (G2 + G2^T) J C.
  const Mat3<T> g_c = MatMul(MatTMul(j, g2), j);
  Mat3<T> g2s;
  for (int r = 0; r < 3; ++r)
    for (int s = 0; s < 3; ++s) g2s.m[r][s] = g2.m[r][s] + g2.m[s][r];
  const Mat3<T> g_j = MatMul(g2s, jc);
  // C = R Sigma R^T.
  *v_cov3d = MatMul(MatTMul(cam.R, g_c), cam.R);
  // Camera-space point: J's dependence, the projected mean and the depth.
  Vec3<T> v_p;
  v_p.x = cam.fx * rz * v_mean2d.x;
  v_p.y = cam.fy * rz * v_mean2d.y;
  v_p.z = -cam.fx * p.x * rz2 * v_mean2d.x - cam.fy * p.y * rz2 * v_mean2d.y + v_depth;
  v_p.z += -cam.fx * rz2 * g_j.m[0][0] - cam.fy * rz2 * g_j.m[1][1];
  if (clamp_x) {
    v_p.z += cam.fx * tx * rz3 * g_j.m[0][2];
  } else {
    v_p.x += -cam.fx * rz2 * g_j.m[0][2];
    v_p.z += T(2) * cam.fx * tx * rz3 * g_j.m[0][2];
  }
  if (clamp_y) {
    v_p.z += cam.fy * ty * rz3 * g_j.m[1][2];
  } else {
    v_p.y += -cam.fy * rz2 * g_j.m[1][2];
    v_p.z += T(2) * cam.fy * ty * rz3 * g_j.m[1][2];
  }
  *v_mean = *v_mean + MatTVec(cam.R, v_p);
}

}  // namespace ccgs::render
