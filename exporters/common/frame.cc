#include "exporters/common/frame.h"

#include <cmath>
#include <cstring>

namespace ccgs::exporters {

ExportFrame::ExportFrame(bool to_rub, int sh_degree)
    : to_rub_(to_rub),
      sh_(to_rub ? std::array<double, 9>{1, 0, 0, 0, -1, 0, 0, 0, -1} : std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1},
          sh_degree) {}

std::string ExportFrame::Description() const {
  return to_rub_ ? "RUB (x right, y up, z back; glTF +Y up): field (x, y, z) exported as (x, -y, -z)"
                 : "field axes (OpenCV: x right, y down, z forward), unchanged";
}

void ExportFrame::Rotation(const float* q, float* out) const {
  std::array<double, 4> r = {q[0], q[1], q[2], q[3]};
  if (to_rub_) r = {r[0], r[1], -r[2], -r[3]};  // R q R^T with R = diag(1, -1, -1)
  double norm = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
  if (!(norm > 0)) r = {1, 0, 0, 0}, norm = 1;
  out[0] = static_cast<float>(r[1] / norm);
  out[1] = static_cast<float>(r[2] / norm);
  out[2] = static_cast<float>(r[3] / norm);
  out[3] = static_cast<float>(r[0] / norm);
}

void ExportFrame::Sh(const float* sh, int k, float* out) const {
  std::memcpy(out, sh, static_cast<std::size_t>(k) * 3 * sizeof(float));
  if (to_rub_) sh_.Apply(out);
}

scene::Bounds ExportFrame::Box(const scene::Bounds& b) const {
  if (!to_rub_ || b.empty()) return b;
  scene::Bounds out;
  out.min = {b.min[0], -b.max[1], -b.max[2]};
  out.max = {b.max[0], -b.min[1], -b.min[2]};
  return out;
}

}  // namespace ccgs::exporters
