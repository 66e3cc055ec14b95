#include "plugins/optimizer_ccgs/training_ops.h"

#include <algorithm>
#include <cstring>
#include <mutex>
#include <vector>

#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "plugins/optimizer_ccgs/dispatch.h"

namespace ccgs::optim {

#if defined(CCGS_OPTIM_CUDA)
void IdentityLossCuda(core::Device, const float*, std::int64_t, const std::int32_t*, const ClassifierBuffers&, float,
                      float*, double*, IdentityLossWorkspace*);
void PlaneLossCuda(core::Device, const float*, std::int64_t, const float*, const float*, const std::uint8_t*, float,
                   float*, double*);
void AccumulateScreenGradientsCuda(core::Device, const std::int32_t*, const float*, std::int64_t, int, int, float*,
                                   float*, float*);
void GatherSampleCuda(core::Device, std::uint64_t, const std::int32_t*, std::int64_t, std::int64_t, const float*,
                      const std::int32_t*, int, std::int32_t*, float*, std::int32_t*);
void ScatterAddRowsCuda(core::Device, const std::int32_t*, std::int64_t, const float*, int, float*);
void AdamGroupsCuda(core::Device, const AdamGroup*, int);
void GatherRowsCuda(core::Device, const void*, void*, std::size_t, const std::int64_t*, const std::uint8_t*, bool,
                    std::int64_t);
void SetRowsCuda(core::Device, const std::int64_t*, std::int64_t, const float*, int, float*);
#endif

namespace {

// Sum over [0, n) of body(begin, end), threaded.
template <typename Body>
double ParallelSum(std::int64_t n, std::int64_t grain, const Body& body) {
  std::mutex merge;
  double total = 0;
  core::ParallelForRange(n, grain, [&](std::int64_t begin, std::int64_t end) {
    const double local = body(begin, end);
    std::lock_guard<std::mutex> lock(merge);
    total += local;
  });
  return total;
}

}  // namespace

void IdentityLoss(core::Device device, const float* features, std::int64_t count, const std::int32_t* targets,
                  const ClassifierBuffers& c, float scale, float* v_features, double* loss_sum,
                  IdentityLossWorkspace* workspace) {
  CCGS_CHECK(c.classes >= 1 && c.classes <= kMaxClasses,
             "identity classifier: " << c.classes << " classes (1.." << kMaxClasses << " supported)");
  if (count <= 0) return;
  CCGS_RUN_ON_CUDA(device, IdentityLossCuda(device, features, count, targets, c, scale, v_features, loss_sum, workspace));
  const bool want_classifier = c.v_weights || c.v_bias;
  std::mutex merge;
  // Chunks accumulate the classifier gradients privately and merge once.
  *loss_sum += ParallelSum(count, 2048, [&](std::int64_t begin, std::int64_t end) {
    std::vector<float> g(c.classes), vw, vb;
    if (want_classifier) {
      vw.assign(static_cast<std::size_t>(c.classes) * c.dim, 0.f);
      vb.assign(c.classes, 0.f);
    }
    double local = 0;
    for (std::int64_t i = begin; i < end; ++i) {
      const int t = targets[i];
      CCGS_CHECK(t < c.classes, "identity cross-entropy: target class " << t << " >= " << c.classes);
      const float* s = features + i * c.dim;
      local += IdentityLossRow(c, s, t, scale, g.data(), v_features ? v_features + i * c.dim : nullptr);
      if (!want_classifier || t < 0) continue;
      for (int k = 0; k < c.classes; ++k) {
        float* w = vw.data() + static_cast<std::size_t>(k) * c.dim;
        for (int d = 0; d < c.dim; ++d) w[d] += g[k] * s[d];
        vb[k] += g[k];
      }
    }
    if (want_classifier) {
      std::lock_guard<std::mutex> lock(merge);
      if (c.v_weights)
        for (std::size_t j = 0; j < vw.size(); ++j) c.v_weights[j] += vw[j];
      if (c.v_bias)
        for (int k = 0; k < c.classes; ++k) c.v_bias[k] += vb[k];
    }
    return local;
  });
}

void PlaneLoss(core::Device device, const float* means, std::int64_t count, const float* plane_points,
               const float* plane_normals, const std::uint8_t* plane_valid, float scale, float* v_means,
               double* loss_sum) {
  if (count <= 0) return;
  CCGS_RUN_ON_CUDA(device, PlaneLossCuda(device, means, count, plane_points, plane_normals, plane_valid, scale,
                                         v_means, loss_sum));
  *loss_sum += ParallelSum(count, 4096, [&](std::int64_t begin, std::int64_t end) {
    double local = 0;
    for (std::int64_t i = begin; i < end; ++i)
      local += PlaneLossAt(i, means, plane_points, plane_normals, plane_valid, scale, v_means);
    return local;
  });
}

void AccumulateScreenGradients(core::Device device, const std::int32_t* radii, const float* v_means2d,
                               std::int64_t count, int width, int height, float* grad_accum, float* grad_count,
                               float* max_radii) {
  if (count <= 0) return;
  CCGS_RUN_ON_CUDA(device, AccumulateScreenGradientsCuda(device, radii, v_means2d, count, width, height, grad_accum,
                                                         grad_count, max_radii));
  core::ParallelForRange(count, 8192, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i)
      AccumulateScreenGradientAt(i, radii, v_means2d, width, height, grad_accum, grad_count, max_radii);
  });
}

void GatherSample(core::Device device, std::uint64_t seed, const std::int32_t* candidates,
                  std::int64_t candidate_count, std::int64_t samples, const float* identity,
                  const std::int32_t* targets, int dim, std::int32_t* rows, float* sample_features,
                  std::int32_t* sample_targets) {
  if (samples <= 0 || candidate_count <= 0) return;
  CCGS_RUN_ON_CUDA(device, GatherSampleCuda(device, seed, candidates, candidate_count, samples, identity, targets,
                                            dim, rows, sample_features, sample_targets));
  for (std::int64_t j = 0; j < samples; ++j) {
    const std::int32_t row = candidates[SampleIndex(seed, j, samples, candidate_count)];
    rows[j] = row;
    sample_targets[j] = targets[row];
    std::copy_n(identity + static_cast<std::int64_t>(row) * dim, dim, sample_features + j * dim);
  }
}

void ScatterAddRows(core::Device device, const std::int32_t* rows, std::int64_t samples, const float* values, int dim,
                    float* target) {
  if (samples <= 0) return;
  CCGS_RUN_ON_CUDA(device, ScatterAddRowsCuda(device, rows, samples, values, dim, target));
  // Serial: rows may repeat.
  for (std::int64_t j = 0; j < samples; ++j) {
    float* out = target + static_cast<std::int64_t>(rows[j]) * dim;
    for (int d = 0; d < dim; ++d) out[d] += values[j * dim + d];
  }
}

void GatherRows(core::Device device, const void* in, void* out, std::size_t row_bytes, const std::int64_t* sources,
                const std::uint8_t* added, bool zero_added, std::int64_t rows) {
  if (rows <= 0 || row_bytes == 0) return;
  CCGS_RUN_ON_CUDA(device, GatherRowsCuda(device, in, out, row_bytes, sources, added, zero_added, rows));
  const auto* src = static_cast<const unsigned char*>(in);
  auto* dst = static_cast<unsigned char*>(out);
  core::ParallelForRange(rows, 4096, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t j = begin; j < end; ++j) {
      if (zero_added && added[j]) std::memset(dst + j * row_bytes, 0, row_bytes);
      else std::memcpy(dst + j * row_bytes, src + sources[j] * row_bytes, row_bytes);
    }
  });
}

void SetRows(core::Device device, const std::int64_t* rows, std::int64_t count, const float* values, int dim,
             float* target) {
  if (count <= 0) return;
  CCGS_RUN_ON_CUDA(device, SetRowsCuda(device, rows, count, values, dim, target));
  for (std::int64_t j = 0; j < count; ++j) std::copy_n(values + j * dim, dim, target + rows[j] * dim);
}

void AdamGroups(core::Device device, const AdamGroup* groups, int count) {
  CCGS_CHECK(count >= 0 && count <= kMaxAdamGroups, "Adam: " << count << " groups (at most " << kMaxAdamGroups << ")");
  CCGS_RUN_ON_CUDA(device, AdamGroupsCuda(device, groups, count));
  // Row by row rather than AdamGroupUpdateAt's per-element index arithmetic: the same update of the
  // same elements, without a division per element.
  for (int g = 0; g < count; ++g) {
    const AdamGroup& group = groups[g];
    const std::int64_t rows = group.count / group.row_stride;
    core::ParallelForRange(rows, std::max<std::int64_t>(1, 16384 / group.row_stride),
                           [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t r = begin; r < end; ++r) {
        const std::int64_t base = r * group.row_stride;
        for (int w = 0; w < group.row_active; ++w) {
          const std::int64_t e = base + w;
          render::AdamUpdate(w < group.row_primary ? group.primary : group.secondary, group.grad[e], group.param + e,
                             group.m + e, group.v + e);
        }
      }
    });
  }
}

}  // namespace ccgs::optim
