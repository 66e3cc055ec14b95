// Local plane fitting for the piecewise-plane constraint, one body for CPU and CUDA: the
// eigen-decomposition of a symmetric 3x3 matrix (cyclic Jacobi), the least-squares plane through
// a set of points (normal = eigenvector of the smallest covariance eigenvalue), the signed
// point-to-plane distance and the split projection x' = x - d n.
#pragma once

#include <cstdint>

#include "framework/render/math_impl.h"

namespace ccgs::render {

template <typename T>
struct Plane {
  Vec3<T> point;   // a point on the plane (the centroid of the fitted points)
  Vec3<T> normal;  // unit normal
};

// Eigenvalues of the symmetric matrix a in ascending order, with the matching unit eigenvectors
// as the columns of *vectors. Cyclic Jacobi rotations: robust for repeated eigenvalues.
template <typename T>
CCGS_INLINE void SymmetricEigen3(const Mat3<T>& a, T values[3], Mat3<T>* vectors) {
  Mat3<T> m = a;
  Mat3<T> v = Zero3<T>();
  v.m[0][0] = v.m[1][1] = v.m[2][2] = T(1);
  const T scale = Abs(m.m[0][0]) + Abs(m.m[1][1]) + Abs(m.m[2][2]) + Abs(m.m[0][1]) + Abs(m.m[0][2]) +
                  Abs(m.m[1][2]);
  for (int sweep = 0; sweep < 32; ++sweep) {
    const T off = Abs(m.m[0][1]) + Abs(m.m[0][2]) + Abs(m.m[1][2]);
    if (!(off > scale * T(1e-14))) break;
    for (int pq = 0; pq < 3; ++pq) {
      const int p = pq == 2 ? 1 : 0;
      const int q = pq == 0 ? 1 : 2;
      const T apq = m.m[p][q];
      if (Abs(apq) <= scale * T(1e-30)) continue;
      const T theta = (m.m[q][q] - m.m[p][p]) / (T(2) * apq);
      const T t = (theta >= T(0) ? T(1) : T(-1)) / (Abs(theta) + Sqrt(theta * theta + T(1)));
      const T c = T(1) / Sqrt(t * t + T(1));
      const T s = t * c;
      // m = J^T m J, v = v J with J the rotation in the (p, q) plane.
      for (int k = 0; k < 3; ++k) {
        const T mkp = m.m[k][p], mkq = m.m[k][q];
        m.m[k][p] = c * mkp - s * mkq;
        m.m[k][q] = s * mkp + c * mkq;
      }
      for (int k = 0; k < 3; ++k) {
        const T mpk = m.m[p][k], mqk = m.m[q][k];
        m.m[p][k] = c * mpk - s * mqk;
        m.m[q][k] = s * mpk + c * mqk;
      }
      for (int k = 0; k < 3; ++k) {
        const T vkp = v.m[k][p], vkq = v.m[k][q];
        v.m[k][p] = c * vkp - s * vkq;
        v.m[k][q] = s * vkp + c * vkq;
      }
    }
  }
  // Sort ascending (three elements: a tiny insertion sort on the columns).
  int order[3] = {0, 1, 2};
  for (int i = 1; i < 3; ++i)
    for (int j = i; j > 0 && m.m[order[j]][order[j]] < m.m[order[j - 1]][order[j - 1]]; --j) {
      const int tmp = order[j];
      order[j] = order[j - 1];
      order[j - 1] = tmp;
    }
  for (int i = 0; i < 3; ++i) {
    values[i] = m.m[order[i]][order[i]];
    for (int k = 0; k < 3; ++k) vectors->m[k][i] = v.m[k][order[i]];
  }
}

// Least-squares plane through k points xyz[indices[i]] (indices null: the first k points of xyz,
// [*, 3]). Returns false when the points do not define a plane (k < 3 or all coincident).
template <typename T>
CCGS_INLINE bool FitPlane(const T* xyz, const std::int32_t* indices, int k, Plane<T>* plane) {
  if (k < 3) return false;
  Vec3<T> c = {T(0), T(0), T(0)};
  for (int i = 0; i < k; ++i) c = c + Load3(xyz + 3 * static_cast<std::int64_t>(indices ? indices[i] : i));
  c = (T(1) / T(k)) * c;
  Mat3<T> cov = Zero3<T>();
  for (int i = 0; i < k; ++i) {
    const Vec3<T> d = Load3(xyz + 3 * static_cast<std::int64_t>(indices ? indices[i] : i)) - c;
    const T e[3] = {d.x, d.y, d.z};
    for (int r = 0; r < 3; ++r)
      for (int s = 0; s < 3; ++s) cov.m[r][s] += e[r] * e[s];
  }
  T values[3];
  Mat3<T> vectors;
  SymmetricEigen3(cov, values, &vectors);
  if (!(values[2] > T(0))) return false;
  Vec3<T> n = {vectors.m[0][0], vectors.m[1][0], vectors.m[2][0]};
  const T len = Sqrt(Dot(n, n));
  plane->point = c;
  plane->normal = (T(1) / len) * n;
  return true;
}

// Signed distance of x from the plane (positive on the normal's side).
template <typename T>
CCGS_INLINE T PointPlaneDistance(const Plane<T>& plane, const Vec3<T>& x) {
  return Dot(x - plane.point, plane.normal);
}

// The split projection x' = x - d n: x moved onto the plane along its normal.
template <typename T>
CCGS_INLINE Vec3<T> ProjectOntoPlane(const Plane<T>& plane, const Vec3<T>& x) {
  return x - PointPlaneDistance(plane, x) * plane.normal;
}

}  // namespace ccgs::render
