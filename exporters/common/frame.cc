#include "exporters/common/frame.h"

#include <cmath>
#include <cstdio>
#include <cstring>

namespace ccgs::exporters {
namespace {

constexpr scene::Mat3d kIdentity = {1, 0, 0, 0, 1, 0, 0, 0, 1};

// Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method).
std::array<double, 4> MatrixToQuaternion(const scene::Mat3d& m) {
  const double trace = m[0] + m[4] + m[8];
  std::array<double, 4> q;
  if (trace > 0) {
    const double s = 2 * std::sqrt(1 + trace);
    q = {s / 4, (m[7] - m[5]) / s, (m[2] - m[6]) / s, (m[3] - m[1]) / s};
  } else if (m[0] > m[4] && m[0] > m[8]) {
    const double s = 2 * std::sqrt(1 + m[0] - m[4] - m[8]);
    q = {(m[7] - m[5]) / s, s / 4, (m[1] + m[3]) / s, (m[2] + m[6]) / s};
  } else if (m[4] > m[8]) {
    const double s = 2 * std::sqrt(1 + m[4] - m[0] - m[8]);
    q = {(m[2] - m[6]) / s, (m[1] + m[3]) / s, s / 4, (m[5] + m[7]) / s};
  } else {
    const double s = 2 * std::sqrt(1 + m[8] - m[0] - m[4]);
    q = {(m[3] - m[1]) / s, (m[2] + m[6]) / s, (m[5] + m[7]) / s, s / 4};
  }
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (double& v : q) v /= n;
  return q;
}

// "x", "-z", … for a row of a signed permutation matrix, else "".
std::string RowExpression(const scene::Mat3d& r, int row) {
  static const char* kAxes[] = {"x", "y", "z"};
  int found = -1;
  for (int c = 0; c < 3; ++c) {
    if (r[row * 3 + c] == 0) continue;
    if (found >= 0 || std::abs(r[row * 3 + c]) != 1) return "";
    found = c;
  }
  if (found < 0) return "";
  return std::string(r[row * 3 + found] < 0 ? "-" : "") + kAxes[found];
}

}  // namespace

ExportFrame::ExportFrame(int sh_degree) : ExportFrame(kIdentity, "", sh_degree) {}

ExportFrame::ExportFrame(const scene::UpAxis& up, int sh_degree)
    : ExportFrame(scene::RotationToYUp(up.up), up.Name(), sh_degree) {}

ExportFrame::ExportFrame(const scene::Mat3d& rotation, std::string up_name, int sh_degree)
    : r_(rotation), q_(MatrixToQuaternion(rotation)), up_name_(std::move(up_name)), sh_(rotation, sh_degree) {
  identity_ = r_ == kIdentity;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (i != j && r_[i * 3 + j] != 0) diagonal_ = false;
    }
  }
}

ExportFrame ExportFrame::YUp(const scene::SceneGraph& scene, bool y_up) {
  return y_up ? ExportFrame(scene.up(), scene.field().sh_degree) : ExportFrame(scene.field().sh_degree);
}

std::string ExportFrame::Description() const {
  if (identity_ && up_name_.empty()) return "field axes, unchanged";
  std::string text = "+Y up (glTF): the field's up axis " + up_name_ + " turned to +Y";
  const std::string x = RowExpression(r_, 0), y = RowExpression(r_, 1), z = RowExpression(r_, 2);
  if (!x.empty() && !y.empty() && !z.empty()) {
    text += ", field (x, y, z) exported as (" + x + ", " + y + ", " + z + ")";
  } else {
    char m[200];
    std::snprintf(m, sizeof m, ", field p exported as R p with R = [[%.6f, %.6f, %.6f], [%.6f, %.6f, %.6f], [%.6f, %.6f, %.6f]]",
                  r_[0], r_[1], r_[2], r_[3], r_[4], r_[5], r_[6], r_[7], r_[8]);
    text += m;
  }
  return text;
}

void ExportFrame::Rotation(const float* q, float* out) const {
  std::array<double, 4> r = {q[0], q[1], q[2], q[3]};
  if (diagonal_) {
    // R q R^T for an axis flip: the vector part turns with R (the ellipsoid is the same as q_R q).
    r = {r[0], r_[0] * r[1], r_[4] * r[2], r_[8] * r[3]};
  } else {
    r = scene::QuaternionMultiply(q_, r);
  }
  double norm = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
  if (!(norm > 0)) r = {1, 0, 0, 0}, norm = 1;
  out[0] = static_cast<float>(r[1] / norm);
  out[1] = static_cast<float>(r[2] / norm);
  out[2] = static_cast<float>(r[3] / norm);
  out[3] = static_cast<float>(r[0] / norm);
}

void ExportFrame::Sh(const float* sh, int k, float* out) const {
  std::memcpy(out, sh, static_cast<std::size_t>(k) * 3 * sizeof(float));
  if (!identity_) sh_.Apply(out);
}

scene::Bounds ExportFrame::Box(const scene::Bounds& b) const {
  if (identity_ || b.empty()) return b;
  scene::Bounds out;
  for (int corner = 0; corner < 8; ++corner) {
    const float p[3] = {(corner & 1) ? b.max[0] : b.min[0], (corner & 2) ? b.max[1] : b.min[1],
                        (corner & 4) ? b.max[2] : b.min[2]};
    float q[3];
    Position(p, q);
    out.Add(q);
  }
  return out;
}

}  // namespace ccgs::exporters
