// render::GaussianParams over an sdk::GaussianField's buffers, checked for the optimiser's layout
// (sh holds [N, K, 3]).
#pragma once

#include "ccgs/sdk/types.h"
#include "framework/core/check.h"
#include "framework/render/rasterizer.h"

namespace ccgs::optim {

inline render::GaussianParams ParamsOf(const sdk::GaussianField& field, int active_sh_degree) {
  const std::size_t n = field.size();
  const int k = field.sh_coefficients();
  CCGS_CHECK(field.means.size() == n * 3 && field.log_scales.size() == n * 3 && field.rotations.size() == n * 4 &&
                 field.sh.size() == n * k * 3 && field.identity.size() == n * field.identity_dim,
             "optimiser: Gaussian buffers disagree with " << n << " Gaussians");
  render::GaussianParams view;
  view.count = static_cast<std::int64_t>(n);
  view.means = field.means.data();
  view.log_scales = field.log_scales.data();
  view.quats = field.rotations.data();
  view.opacity_logits = field.opacity_logits.data();
  view.sh = field.sh.data();
  view.sh_coefficients = k;
  view.sh_degree = std::min(active_sh_degree, field.sh_degree);
  view.features = field.identity.empty() ? nullptr : field.identity.data();
  view.feature_dim = field.identity.empty() ? 0 : field.identity_dim;
  return view;
}

}  // namespace ccgs::optim
