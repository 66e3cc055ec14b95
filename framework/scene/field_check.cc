#include "framework/scene/field_check.h"

#include <cmath>

#include "framework/core/check.h"

namespace ccgs::scene {

void CheckField(const sdk::GaussianField& f, const std::string& what) {
  const std::size_t n = f.size();
  CCGS_CHECK_INPUT(f.sh_degree >= 0 && f.sh_degree <= 3, what << ": SH degree " << f.sh_degree << " is not in 0..3");
  CCGS_CHECK_INPUT(f.identity_dim >= 0, what << ": identity_dim is " << f.identity_dim);
  auto expect = [&](std::size_t actual, std::size_t per, const char* name) {
    CCGS_CHECK_INPUT(actual == n * per, what << ": " << name << " holds " << actual << " values, expected "
                                            << n * per << " for " << n << " Gaussians");
  };
  expect(f.means.size(), 3, "means");
  expect(f.log_scales.size(), 3, "log_scales");
  expect(f.rotations.size(), 4, "rotations");
  expect(f.labels.size(), 1, "labels");
  expect(f.sh.size(), static_cast<std::size_t>(f.sh_coefficients()) * 3, "sh");
  if (!f.identity.empty()) expect(f.identity.size(), static_cast<std::size_t>(f.identity_dim), "identity");
  const std::size_t k = f.class_labels.size();
  CCGS_CHECK_INPUT(f.classifier_bias.size() == k && f.classifier_weights.size() == k * f.identity_dim,
                   what << ": classifier has " << k << " class labels, " << f.classifier_bias.size()
                        << " biases and " << f.classifier_weights.size() << " weights (identity_dim "
                        << f.identity_dim << ")");
}

bool FiniteGaussian(const sdk::GaussianField& f, std::size_t r) {
  const auto finite = [](const float* v, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(v[i])) return false;
    }
    return true;
  };
  const std::size_t sh_per = static_cast<std::size_t>(f.sh_coefficients()) * 3;
  const std::size_t id = static_cast<std::size_t>(f.identity.empty() ? 0 : f.identity_dim);
  for (int a = 0; a < 3; ++a) {
    if (!(f.log_scales[r * 3 + a] < 88.0f)) return false;  // exp(88.7) is float's maximum
  }
  return finite(&f.means[r * 3], 3) && finite(&f.log_scales[r * 3], 3) && finite(&f.rotations[r * 4], 4) &&
         finite(&f.opacity_logits[r], 1) && finite(&f.sh[r * sh_per], sh_per) &&
         (id == 0 || finite(&f.identity[r * id], id));
}

}  // namespace ccgs::scene
