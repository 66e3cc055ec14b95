// Small fixed-size vectors and matrices for the per-element maths that CPU and CUDA back ends
// share (CCGS_HOST_DEVICE, no dependencies). T is float on every back end; double is used by the
// CPU back end's finite-difference tests.
#pragma once

#include <cmath>

#include "framework/core/host_device.h"

namespace ccgs::render {

template <typename T>
struct Vec2 {
  T x, y;
};

template <typename T>
struct Vec3 {
  T x, y, z;
};

template <typename T>
struct Vec4 {
  T w, x, y, z;  // quaternion order
};

// Row-major 3x3: m[row][col].
template <typename T>
struct Mat3 {
  T m[3][3];
};

// Symmetric 2x2 [[a, b], [b, c]].
template <typename T>
struct Sym2 {
  T a, b, c;
};

template <typename T>
CCGS_INLINE Vec3<T> Load3(const T* p) {
  return {p[0], p[1], p[2]};
}
template <typename T>
CCGS_INLINE void Store3(T* p, const Vec3<T>& v) {
  p[0] = v.x;
  p[1] = v.y;
  p[2] = v.z;
}
template <typename T>
CCGS_INLINE Vec3<T> operator+(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <typename T>
CCGS_INLINE Vec3<T> operator-(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <typename T>
CCGS_INLINE Vec3<T> operator*(T s, const Vec3<T>& a) {
  return {s * a.x, s * a.y, s * a.z};
}
template <typename T>
CCGS_INLINE T Dot(const Vec3<T>& a, const Vec3<T>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <typename T>
CCGS_INLINE Vec3<T> Cross(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

template <typename T>
CCGS_INLINE Mat3<T> Zero3() {
  Mat3<T> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = T(0);
  return r;
}
template <typename T>
CCGS_INLINE Mat3<T> MatMul(const Mat3<T>& a, const Mat3<T>& b) {
  Mat3<T> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = a.m[i][0] * b.m[0][j] + a.m[i][1] * b.m[1][j] + a.m[i][2] * b.m[2][j];
  return r;
}
template <typename T>
CCGS_INLINE Mat3<T> Transpose(const Mat3<T>& a) {
  Mat3<T> r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.m[i][j] = a.m[j][i];
  return r;
}
// a * b^T
template <typename T>
CCGS_INLINE Mat3<T> MatMulT(const Mat3<T>& a, const Mat3<T>& b) {
  return MatMul(a, Transpose(b));
}
// a^T * b
template <typename T>
CCGS_INLINE Mat3<T> MatTMul(const Mat3<T>& a, const Mat3<T>& b) {
  return MatMul(Transpose(a), b);
}
template <typename T>
CCGS_INLINE Vec3<T> MatVec(const Mat3<T>& a, const Vec3<T>& v) {
  return {a.m[0][0] * v.x + a.m[0][1] * v.y + a.m[0][2] * v.z,
          a.m[1][0] * v.x + a.m[1][1] * v.y + a.m[1][2] * v.z,
          a.m[2][0] * v.x + a.m[2][1] * v.y + a.m[2][2] * v.z};
}
template <typename T>
CCGS_INLINE Vec3<T> MatTVec(const Mat3<T>& a, const Vec3<T>& v) {
  return {a.m[0][0] * v.x + a.m[1][0] * v.y + a.m[2][0] * v.z,
          a.m[0][1] * v.x + a.m[1][1] * v.y + a.m[2][1] * v.z,
          a.m[0][2] * v.x + a.m[1][2] * v.y + a.m[2][2] * v.z};
}

// Maths functions that resolve to the float or double overload on host and device alike.
template <typename T>
CCGS_INLINE T Exp(T x) {
  using std::exp;
  return exp(x);
}
template <typename T>
CCGS_INLINE T Sqrt(T x) {
  using std::sqrt;
  return sqrt(x);
}
template <typename T>
CCGS_INLINE T Log(T x) {
  using std::log;
  return log(x);
}
template <typename T>
CCGS_INLINE T Ceil(T x) {
  using std::ceil;
  return ceil(x);
}
template <typename T>
CCGS_INLINE T Abs(T x) {
  return x < T(0) ? -x : x;
}
template <typename T>
CCGS_INLINE T Min(T a, T b) {
  return b < a ? b : a;
}
template <typename T>
CCGS_INLINE T Max(T a, T b) {
  return a < b ? b : a;
}

template <typename T>
CCGS_INLINE T Sigmoid(T x) {
  return T(1) / (T(1) + Exp(-x));
}

}  // namespace ccgs::render
