#include "plugins/optimizer_ccgs/densify.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <type_traits>

#include "framework/render/plane_impl.h"
#include "framework/render/projection_impl.h"

namespace ccgs::optim {

namespace {

float MaxScale(const GaussianState& s, std::int64_t i) {
  const float* l = s.field.log_scales.data() + i * 3;
  return std::exp(std::max({l[0], l[1], l[2]}));
}

}  // namespace

DensifyPlan PlanDensify(const GaussianState& s, const DensifyOptions& options, std::mt19937_64* rng) {
  DensifyPlan plan;
  DensifyResult& result = plan.result;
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

  // The rows before pruning, in order: every original, the clones, two children per split parent
  // (sampled from the parent's Gaussian, scales shrunk by 1 / 1.6, projected onto its plane).
  struct Row {
    std::int64_t source;
    bool added;
    int child = -1;  // index into the children's means / scales
  };
  std::vector<Row> rows;
  rows.reserve(n + clones.size() + 2 * splits.size());
  for (std::int64_t i = 0; i < n; ++i) rows.push_back({i, false});
  for (std::int64_t i : clones) rows.push_back({i, true});
  std::normal_distribution<float> normal(0.f, 1.f);
  const float shrink = std::log(1.6f);
  std::vector<float> child_means, child_log_scales;
  for (std::int64_t parent : splits) {
    for (int twice = 0; twice < 2; ++twice) {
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
      rows.push_back({parent, true, static_cast<int>(child_means.size() / 3)});
      child_means.insert(child_means.end(), {x.x, x.y, x.z});
      for (int k = 0; k < 3; ++k) child_log_scales.push_back(ls[k] - shrink);
    }
  }

  // Remove split parents and prune (added rows have no screen radius yet).
  std::vector<std::uint8_t> keep(rows.size(), 1);
  for (std::int64_t i : splits) keep[i] = 0;
  const float max_world = static_cast<float>(options.max_world_scale * options.extent);
  std::int64_t pruned = 0;
  for (std::size_t j = 0; j < rows.size(); ++j) {
    if (!keep[j]) continue;
    const Row& row = rows[j];
    const float opacity = 1.f / (1.f + std::exp(-s.field.opacity_logits[row.source]));
    bool prune = opacity < options.min_opacity;
    if (options.prune_large) {
      const float radius = row.added ? 0.f : s.max_radii[row.source];
      const float scale = row.child >= 0 ? std::exp(*std::max_element(child_log_scales.begin() + row.child * 3,
                                                                      child_log_scales.begin() + row.child * 3 + 3))
                                         : MaxScale(s, row.source);
      prune = prune || radius > options.max_screen_radius || scale > max_world;
    }
    if (prune) {
      keep[j] = 0;
      ++pruned;
    }
  }
  // Never prune everything.
  if (std::none_of(keep.begin(), keep.end(), [](std::uint8_t k) { return k != 0; })) {
    keep.assign(rows.size(), 1);
    for (std::int64_t i : splits) keep[i] = 0;
    pruned = 0;
  }
  result.pruned = pruned;
  for (std::size_t j = 0; j < rows.size(); ++j) {
    if (!keep[j]) continue;
    const Row& row = rows[j];
    if (row.child >= 0) {
      plan.child_rows.push_back(static_cast<std::int64_t>(plan.sources.size()));
      for (int k = 0; k < 3; ++k) {
        plan.child_means.push_back(child_means[row.child * 3 + k]);
        plan.child_log_scales.push_back(child_log_scales[row.child * 3 + k]);
      }
    }
    plan.sources.push_back(row.source);
    plan.added.push_back(row.added ? 1 : 0);
  }
  return plan;
}

void ApplyDensifyPlan(const DensifyPlan& plan, GaussianState* state, const std::function<bool(const char*)>& carry) {
  GaussianState& s = *state;
  const std::size_t rows = plan.sources.size();
  VisitArrays(s, [&](const char* name, auto& array, int stride, bool zeroed) {
    using Array = std::remove_reference_t<decltype(array)>;
    if (carry && !carry(name)) {
      array.resize(rows * stride);
      return;
    }
    Array out(rows * stride);
    for (std::size_t j = 0; j < rows; ++j) {
      if (zeroed && plan.added[j]) continue;  // fresh moments and statistics
      std::copy_n(array.begin() + plan.sources[j] * stride, stride, out.begin() + j * stride);
    }
    array = std::move(out);
  });
  if (!carry) {
    for (std::size_t c = 0; c < plan.child_rows.size(); ++c) {
      std::copy_n(plan.child_means.data() + c * 3, 3, s.field.means.data() + plan.child_rows[c] * 3);
      std::copy_n(plan.child_log_scales.data() + c * 3, 3, s.field.log_scales.data() + plan.child_rows[c] * 3);
    }
  }
  s.ResetStatistics();
}

DensifyResult Densify(GaussianState* state, const DensifyOptions& options, std::mt19937_64* rng) {
  const DensifyPlan plan = PlanDensify(*state, options, rng);
  ApplyDensifyPlan(plan, state);
  return plan.result;
}

void ResetOpacity(GaussianState* state, float max_opacity) {
  const float logit = std::log(max_opacity / (1.f - max_opacity));
  for (float& l : state->field.opacity_logits) l = std::min(l, logit);
  std::fill(state->m_opacity.m.begin(), state->m_opacity.m.end(), 0.f);
  std::fill(state->m_opacity.v.begin(), state->m_opacity.v.end(), 0.f);
}

}  // namespace ccgs::optim
