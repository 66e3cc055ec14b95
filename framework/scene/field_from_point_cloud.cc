#include "framework/scene/field_from_point_cloud.h"

#include <array>
#include <cmath>
#include <map>
#include <random>

#include "framework/core/check.h"

namespace ccgs::scene {

void FieldFromPointCloudOptions::Check() const {
  CCGS_CHECK_INPUT(scale > 0 && std::isfinite(scale), "FieldFromPointCloudOptions.scale must be > 0, is " << scale);
  CCGS_CHECK_INPUT(opacity > 0 && opacity < 1, "FieldFromPointCloudOptions.opacity must be in (0, 1), is " << opacity);
  CCGS_CHECK_INPUT(sh_degree >= 0 && sh_degree <= 3, "FieldFromPointCloudOptions.sh_degree must be 0..3, is " << sh_degree);
  CCGS_CHECK_INPUT(identity_dim >= 0, "FieldFromPointCloudOptions.identity_dim must be >= 0, is " << identity_dim);
}

std::vector<float> IdentityForLabel(sdk::label_t label, int identity_dim) {
  std::vector<float> v(identity_dim, 0.0f);
  if (identity_dim == 0) return v;
  std::mt19937 rng(static_cast<std::uint32_t>(label) * 2654435761u + 12345u);
  std::normal_distribution<float> normal;
  double norm = 0;
  for (float& x : v) {
    x = normal(rng);
    norm += static_cast<double>(x) * x;
  }
  norm = std::sqrt(norm);
  for (float& x : v) x = static_cast<float>(x / norm);
  return v;
}

sdk::GaussianField FieldFromPointCloud(const sdk::SegmentedPointCloud& cloud, const FieldFromPointCloudOptions& o) {
  o.Check();
  const std::size_t n = cloud.size();
  CCGS_CHECK_INPUT(cloud.xyz.size() == n * 3 && (cloud.rgb.empty() || cloud.rgb.size() == n * 3),
                   "segmented point cloud: " << cloud.xyz.size() << " xyz values and " << cloud.rgb.size()
                                             << " rgb values for " << n << " labels");
  sdk::GaussianField f;
  f.sh_degree = o.sh_degree;
  f.identity_dim = o.identity_dim;
  const std::size_t sh_per = static_cast<std::size_t>(f.sh_coefficients()) * 3;
  f.means = cloud.xyz;
  f.log_scales.assign(n * 3, std::log(o.scale));
  f.rotations.assign(n * 4, 0.0f);
  f.opacity_logits.assign(n, std::log(o.opacity / (1 - o.opacity)));
  f.sh.assign(n * sh_per, 0.0f);
  f.labels = cloud.labels;
  constexpr float kC0 = 0.28209479177387814f;
  std::map<sdk::label_t, std::vector<float>> identities;
  for (const sdk::label_t label : cloud.labels) {
    CCGS_CHECK_INPUT(label >= 0, "segmented point cloud: negative label " << label);
    if (!identities.count(label)) identities[label] = IdentityForLabel(label, o.identity_dim);
  }
  f.identity.resize(n * o.identity_dim);
  for (std::size_t i = 0; i < n; ++i) {
    f.rotations[i * 4] = 1.0f;
    for (int c = 0; c < 3; ++c) {
      const float colour = cloud.rgb.empty() ? 0.5f : cloud.rgb[i * 3 + c] / 255.0f;
      f.sh[i * sh_per + c] = (colour - 0.5f) / kC0;
    }
    const auto& id = identities[f.labels[i]];
    std::copy(id.begin(), id.end(), f.identity.begin() + i * o.identity_dim);
  }
  if (o.identity_dim > 0) {
    for (const auto& [label, id] : identities) {
      f.class_labels.push_back(label);
      f.classifier_bias.push_back(0.0f);
      f.classifier_weights.insert(f.classifier_weights.end(), id.begin(), id.end());
    }
  }
  return f;
}

sdk::GaussianField FieldFromPointCloud(const sdk::SegmentedPointCloud& cloud, float scale) {
  FieldFromPointCloudOptions options;
  options.scale = scale;
  return FieldFromPointCloud(cloud, options);
}

sdk::GaussianField RandomField(const RandomFieldOptions& o) {
  CCGS_CHECK_INPUT(o.objects >= 1, "RandomFieldOptions.objects must be >= 1, is " << o.objects);
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  std::normal_distribution<float> normal;
  std::vector<std::array<float, 3>> centres(o.objects + 1);
  for (auto& c : centres) c = {4 * uniform(rng), 4 * uniform(rng), 4 * uniform(rng) + 6};
  sdk::SegmentedPointCloud cloud;
  cloud.xyz.resize(o.gaussians * 3);
  cloud.rgb.resize(o.gaussians * 3);
  cloud.labels.resize(o.gaussians);
  for (std::size_t i = 0; i < o.gaussians; ++i) {
    const bool unlabelled = o.unlabelled_every > 0 && i % o.unlabelled_every == 0;
    const sdk::label_t label = unlabelled ? sdk::kNoObject : static_cast<sdk::label_t>(1 + i % o.objects);
    const auto& c = centres[label];
    for (int a = 0; a < 3; ++a) cloud.xyz[i * 3 + a] = c[a] + 0.5f * normal(rng);
    for (int a = 0; a < 3; ++a) cloud.rgb[i * 3 + a] = static_cast<std::uint8_t>(rng() & 0xFF);
    cloud.labels[i] = label;
  }
  FieldFromPointCloudOptions fo;
  fo.sh_degree = o.sh_degree;
  fo.identity_dim = o.identity_dim;
  sdk::GaussianField f = FieldFromPointCloud(cloud, fo);
  const std::size_t sh_per = static_cast<std::size_t>(f.sh_coefficients()) * 3;
  for (std::size_t i = 0; i < o.gaussians; ++i) {
    for (int a = 0; a < 3; ++a) f.log_scales[i * 3 + a] = -4.0f + uniform(rng);
    for (int a = 0; a < 4; ++a) f.rotations[i * 4 + a] = normal(rng);
    f.opacity_logits[i] = 3 * uniform(rng);
    for (std::size_t j = 3; j < sh_per; ++j) f.sh[i * sh_per + j] = 0.2f * uniform(rng);
  }
  return f;
}

}  // namespace ccgs::scene
