#include "plugins/optimizer_ccgs/densify.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "framework/render/plane_impl.h"
#include "framework/render/projection_impl.h"

namespace ccgs::optim {

namespace {

float MaxScale(const GaussianState& s, std::int64_t i) {
  const float* l = s.field.log_scales.data() + i * 3;
  return std::exp(std::max({l[0], l[1], l[2]}));
}

}  // namespace

DensifyResult Densify(GaussianState* state, const DensifyOptions& options, std::mt19937_64* rng) {
  GaussianState& s = *state;
  DensifyResult result;
  const std::int64_t n = s.size();
  const float dense = static_cast<float>(options.percent_dense * options.extent);
  std::vector<std::int64_t> candidates;
  std::vector<float> grad(n, 0.f);
  for (std::int64_t i = 0; i < n; ++i) {
    grad[i] = s.grad_count[i] > 0 ? s.grad_accum[i] / s.grad_count[i] : 0.f;
    if (grad[i] >= options.grad_threshold) candidates.push_back(i);
  }
  // Budget: a clone adds one Gaussian, a split adds one net (two children replace the parent).
  const std::int64_t budget = std::max<std::int64_t>(0, options.max_gaussians - n);
  if (static_cast<std::int64_t>(candidates.size()) > budget) {
    std::nth_element(candidates.begin(), candidates.begin() + budget, candidates.end(),
                     [&](std::int64_t a, std::int64_t b) { return grad[a] > grad[b]; });
    candidates.resize(budget);
    std::sort(candidates.begin(), candidates.end());
  }
  std::vector<std::int64_t> clones, splits;
  for (std::int64_t i : candidates) (MaxScale(s, i) <= dense ? clones : splits).push_back(i);
  result.cloned = static_cast<std::int64_t>(clones.size());
  result.split = static_cast<std::int64_t>(splits.size());

  s.AppendCopies(clones);
  // Two children per split parent, sampled from the parent's Gaussian, scales shrunk by 1 / 1.6.
  std::vector<std::int64_t> parents;
  parents.reserve(splits.size() * 2);
  for (std::int64_t i : splits) parents.insert(parents.end(), {i, i});
  const std::int64_t first_child = s.AppendCopies(parents);
  std::normal_distribution<float> normal(0.f, 1.f);
  const float shrink = std::log(1.6f);
  for (std::size_t c = 0; c < parents.size(); ++c) {
    const std::int64_t child = first_child + static_cast<std::int64_t>(c);
    const std::int64_t parent = parents[c];
    const float* ls = s.field.log_scales.data() + parent * 3;
    const float* q = s.field.rotations.data() + parent * 4;
    const render::Mat3<float> r = render::QuatToRotation(render::Vec4<float>{q[0], q[1], q[2], q[3]});
    const render::Vec3<float> local{std::exp(ls[0]) * normal(*rng), std::exp(ls[1]) * normal(*rng),
                                    std::exp(ls[2]) * normal(*rng)};
    render::Vec3<float> x = render::Load3(s.field.means.data() + parent * 3) + render::MatVec(r, local);
    if (options.split_projection && s.planes.valid[parent]) {
      const render::Plane<float> plane{render::Load3(s.planes.points.data() + parent * 3),
                                       render::Load3(s.planes.normals.data() + parent * 3)};
      x = render::ProjectOntoPlane(plane, x);
    }
    render::Store3(s.field.means.data() + child * 3, x);
    for (int k = 0; k < 3; ++k) s.field.log_scales[child * 3 + k] = ls[k] - shrink;
  }

  // Remove split parents and prune.
  const std::int64_t total = s.size();
  std::vector<std::uint8_t> keep(total, 1);
  for (std::int64_t i : splits) keep[i] = 0;
  const float max_world = static_cast<float>(options.max_world_scale * options.extent);
  for (std::int64_t i = 0; i < total; ++i) {
    if (!keep[i]) continue;
    const float opacity = 1.f / (1.f + std::exp(-s.field.opacity_logits[i]));
    bool prune = opacity < options.min_opacity;
    if (options.prune_large) {
      prune = prune || s.max_radii[i] > options.max_screen_radius || MaxScale(s, i) > max_world;
    }
    if (prune) {
      keep[i] = 0;
      ++result.pruned;
    }
  }
  // Never prune everything.
  if (std::none_of(keep.begin(), keep.end(), [](std::uint8_t k) { return k != 0; })) {
    keep.assign(total, 1);
    for (std::int64_t i : splits) keep[i] = 0;
    result.pruned = 0;
  }
  s.Keep(keep);
  s.ResetStatistics();
  return result;
}

void ResetOpacity(GaussianState* state, float max_opacity) {
  const float logit = std::log(max_opacity / (1.f - max_opacity));
  for (float& l : state->field.opacity_logits) l = std::min(l, logit);
  std::fill(state->m_opacity.m.begin(), state->m_opacity.m.end(), 0.f);
  std::fill(state->m_opacity.v.begin(), state->m_opacity.v.end(), 0.f);
}

}  // namespace ccgs::optim
