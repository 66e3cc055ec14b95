#include "plugins/optimizer_ccgs/gaussian_state.h"

#include <algorithm>

#include "framework/core/check.h"

namespace ccgs::optim {


void GaussianState::ResetAuxiliary() {
  const std::int64_t n = size();
  VisitArrays(*this, [&](const char*, auto& array, int stride, bool zeroed) {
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
  VisitArrays(*this, [&](const char*, auto& array, int stride, bool) {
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
  VisitArrays(*this, [&](const char*, auto& array, int stride, bool zeroed) {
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
  VisitArrays(const_cast<GaussianState&>(*this), [&](const char* name, auto& array, int stride, bool) {
    CCGS_CHECK(array.size() == static_cast<std::size_t>(n) * stride,
               "optimiser state: '" << name << "' has " << array.size() << " values for " << n << " Gaussians x "
                                    << stride);
  });
}

}  // namespace ccgs::optim
