// The optimiser's per-iteration operations on either back end (CPU threaded, CUDA), each from the
// one per-element body in training_ops_impl.h: the identity cross-entropy (L_2d on rendered
// features, L_3d on sampled Gaussians), the plane distance loss, the densification statistics, the
// L_3d sample gather/scatter and the fused Adam step over every parameter group. Every pointer is
// in the memory of `device`; losses are added to device-side sums so that nothing waits for the
// device until the trainer reads them.
#pragma once

#include <cstdint>

#include "framework/core/device.h"
#include "framework/render/device_array.h"
#include "framework/render/image_loss.h"
#include "plugins/optimizer_ccgs/training_ops_impl.h"

namespace ccgs::optim {

// Scratch of IdentityLoss reused across calls: [count, K] logit gradients (CUDA).
struct IdentityLossWorkspace {
  explicit IdentityLossWorkspace(core::Device device = {}) : logit_grads(device) {}
  render::DeviceArray<float> logit_grads;
};

// Cross-entropy of softmax(W s_i + b) against targets[i] for the rows i of [0, count) whose target is
// >= 0: adds the summed (unscaled) loss to *loss_sum; writes scale * dCE/ds_i into v_features
// ([count, D], overwritten, 0 for ignored rows; may be null); adds scale * dCE/dW and dCE/db into
// the classifier's gradients.
void IdentityLoss(core::Device device, const float* features /* [count, D] */, std::int64_t count,
                  const std::int32_t* targets /* [count] */, const ClassifierBuffers& classifier, float scale,
                  float* v_features, double* loss_sum, IdentityLossWorkspace* workspace);

// L_plane over [0, count): adds sum |n . (x - p)| over the Gaussians with a plane to *loss_sum and
// scale * its gradient to v_means ([count, 3]; may be null).
void PlaneLoss(core::Device device, const float* means, std::int64_t count, const float* plane_points,
               const float* plane_normals, const std::uint8_t* plane_valid, float scale, float* v_means,
               double* loss_sum);

// Adds a view's screen gradients and radii to the densification statistics ([count] each).
void AccumulateScreenGradients(core::Device device, const std::int32_t* radii, const float* v_means2d,
                               std::int64_t count, int width, int height, float* grad_accum, float* grad_count,
                               float* max_radii);

// Draws `samples` rows among `candidates` ([candidate_count] Gaussian indices) with SampleIndex
// (every candidate once when samples == candidate_count) and gathers their identities ([samples, D])
// and targets.
void GatherSample(core::Device device, std::uint64_t seed, const std::int32_t* candidates,
                  std::int64_t candidate_count, std::int64_t samples, const float* identity,
                  const std::int32_t* targets, int dim, std::int32_t* rows, float* sample_features,
                  std::int32_t* sample_targets);

// target[rows[j], :] += values[j, :] for j in [0, samples) (rows may repeat).
void ScatterAddRows(core::Device device, const std::int32_t* rows, std::int64_t samples, const float* values,
                    int dim, float* target);

// Densification on the device: out row j = in row sources[j] (row_bytes bytes each), or zeros when
// zero_added and added[j]; rows [rows] of sources / added.
void GatherRows(core::Device device, const void* in, void* out, std::size_t row_bytes, const std::int64_t* sources,
                const std::uint8_t* added, bool zero_added, std::int64_t rows);

// target[rows[j], :] = values[j, :] for j in [0, count).
void SetRows(core::Device device, const std::int64_t* rows, std::int64_t count, const float* values, int dim,
             float* target);

inline constexpr int kMaxAdamGroups = 12;

// One Adam step over every group (one kernel launch on CUDA).
void AdamGroups(core::Device device, const AdamGroup* groups, int count);

}  // namespace ccgs::optim
