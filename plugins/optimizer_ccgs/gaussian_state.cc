#include "plugins/optimizer_ccgs/gaussian_state.h"

#include <algorithm>

#include "framework/core/check.h"

namespace ccgs::optim {

namespace {

// Visits every per-Gaussian array with its row length and whether it is zeroed on copy.
template <typename F>
void Visit(GaussianState& s, F&& f) {
  const int k_sh = s.field.sh_coefficients() * 3;
  const int d = s.field.identity_dim;
  f("means", s.field.means, 3, false);
  f("log_scales", s.field.log_scales, 3, false);
  f("rotations", s.field.rotations, 4, false);
  f("opacity_logits", s.field.opacity_logits, 1, false);
  f("sh", s.field.sh, k_sh, false);
  f("identity", s.field.identity, d, false);
  f("labels", s.field.labels, 1, false);
  f("targets", s.targets, 1, false);
  f("plane points", s.planes.points, 3, false);
  f("plane normals", s.planes.normals, 3, false);
  f("plane valid", s.planes.valid, 1, false);
  f("means moments m", s.m_means.m, 3, true);
  f("means moments v", s.m_means.v, 3, true);
  f("log_scales moments m", s.m_log_scales.m, 3, true);
  f("log_scales moments v", s.m_log_scales.v, 3, true);
  f("rotations moments m", s.m_rotations.m, 4, true);
  f("rotations moments v", s.m_rotations.v, 4, true);
  f("opacity moments m", s.m_opacity.m, 1, true);
  f("opacity moments v", s.m_opacity.v, 1, true);
  f("sh moments m", s.m_sh.m, k_sh, true);
  f("sh moments v", s.m_sh.v, k_sh, true);
  f("identity moments m", s.m_identity.m, d, true);
  f("identity moments v", s.m_identity.v, d, true);
  f("grad_accum", s.grad_accum, 1, true);
  f("grad_count", s.grad_count, 1, true);
  f("max_radii", s.max_radii, 1, true);
}

}  // namespace

void GaussianState::ResetAuxiliary() {
  const std::int64_t n = size();
  Visit(*this, [&](const char*, auto& array, int stride, bool zeroed) {
    if (zeroed) array.assign(static_cast<std::size_t>(n) * stride, 0);
  });
  targets.resize(n, -1);
  planes.points.assign(n * 3, 0.f);
  planes.normals.assign(n * 3, 0.f);
  planes.valid.assign(n, 0);
  if (field.labels.size() != static_cast<std::size_t>(n)) field.labels.assign(n, sdk::kNoObject);
}

void GaussianState::ResetStatistics() {
  std::fill(grad_accum.begin(), grad_accum.end(), 0.f);
  std::fill(grad_count.begin(), grad_count.end(), 0.f);
  std::fill(max_radii.begin(), max_radii.end(), 0.f);
}

void GaussianState::Keep(const std::vector<std::uint8_t>& keep) {
  const std::int64_t n = size();
  CCGS_CHECK(static_cast<std::int64_t>(keep.size()) == n, "keep mask has " << keep.size() << " rows, state " << n);
  Visit(*this, [&](const char*, auto& array, int stride, bool) {
    std::size_t out = 0;
    for (std::int64_t i = 0; i < n; ++i) {
      if (!keep[i]) continue;
      if (out != static_cast<std::size_t>(i) * stride) {
        std::copy_n(array.begin() + i * stride, stride, array.begin() + out);
      }
      out += stride;
    }
    array.resize(out);
  });
}

std::int64_t GaussianState::AppendCopies(const std::vector<std::int64_t>& sources) {
  const std::int64_t n = size();
  Visit(*this, [&](const char*, auto& array, int stride, bool zeroed) {
    array.reserve(array.size() + sources.size() * stride);
    for (std::int64_t src : sources) {
      if (zeroed) {
        array.insert(array.end(), stride, 0);
      } else {
        for (int j = 0; j < stride; ++j) array.push_back(array[src * stride + j]);
      }
    }
  });
  return n;
}

void GaussianState::CheckConsistent() const {
  const std::int64_t n = size();
  Visit(const_cast<GaussianState&>(*this), [&](const char* name, auto& array, int stride, bool) {
    CCGS_CHECK(array.size() == static_cast<std::size_t>(n) * stride,
               "optimiser state: '" << name << "' has " << array.size() << " values for " << n << " Gaussians x "
                                    << stride);
  });
}

}  // namespace ccgs::optim
