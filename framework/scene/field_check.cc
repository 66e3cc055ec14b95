#include "framework/scene/field_check.h"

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

}  // namespace ccgs::scene
