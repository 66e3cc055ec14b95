// CUDA kernels of the optimiser's per-iteration operations: one thread per element calling the
// training_ops_impl.h body; loss sums reduced within a warp before one atomic add; the classifier
// gradient of the cross-entropy as a second pass over the stored logit gradients (chunks of rows
// per block, one atomic per weight per block).
#include "framework/render/cuda_helpers.cuh"
#include "plugins/optimizer_ccgs/training_ops.h"

namespace ccgs::optim {

namespace {

using render::cuda::Blocks;
using render::cuda::kThreads;
using render::cuda::ThreadIndex;
using render::cuda::WarpAtomicAdd;

constexpr int kRowsPerBlock = 1024;  // rows one block of the classifier-gradient pass sums

__global__ void IdentityLossKernel(const float* features, std::int64_t count, const std::int32_t* targets,
                                   ClassifierBuffers c, float scale, float* v_features, float* logit_grads,
                                   double* loss_sum) {
  const std::int64_t i = ThreadIndex();
  float loss = 0.f;
  if (i < count) {
    loss = IdentityLossRow(c, features + i * c.dim, targets[i], scale, logit_grads + i * c.classes,
                           v_features ? v_features + i * c.dim : nullptr);
  }
  WarpAtomicAdd(loss_sum, static_cast<double>(loss));
}

// dW[k, d] += sum_i g[i, k] s[i, d] and db[k] += sum_i g[i, k] over this block's rows.
__global__ void ClassifierGradientKernel(const float* features, const float* logit_grads, std::int64_t count,
                                         ClassifierBuffers c) {
  const std::int64_t begin = static_cast<std::int64_t>(blockIdx.x) * kRowsPerBlock;
  const std::int64_t end = min(count, begin + kRowsPerBlock);
  const int pairs = c.classes * c.dim;
  for (int e = threadIdx.x; e < pairs + c.classes; e += blockDim.x) {
    float acc = 0.f;
    if (e < pairs) {
      const int k = e / c.dim, d = e % c.dim;
      for (std::int64_t i = begin; i < end; ++i) acc += logit_grads[i * c.classes + k] * features[i * c.dim + d];
      if (c.v_weights && acc != 0.f) atomicAdd(c.v_weights + e, acc);
    } else {
      const int k = e - pairs;
      for (std::int64_t i = begin; i < end; ++i) acc += logit_grads[i * c.classes + k];
      if (c.v_bias && acc != 0.f) atomicAdd(c.v_bias + k, acc);
    }
  }
}

__global__ void PlaneLossKernel(const float* means, std::int64_t count, const float* points, const float* normals,
                                const std::uint8_t* valid, float scale, float* v_means, double* loss_sum) {
  const std::int64_t i = ThreadIndex();
  const float d = i < count ? PlaneLossAt(i, means, points, normals, valid, scale, v_means) : 0.f;
  WarpAtomicAdd(loss_sum, static_cast<double>(d));
}

__global__ void DepthLossKernel(const float* depth, const float* alpha, const float* target, std::int64_t count,
                                float scale, float* v_depth, float* v_alpha, double* loss_sum) {
  const std::int64_t i = ThreadIndex();
  const float l = i < count ? DepthLossAt(i, depth, alpha, target, scale, v_depth, v_alpha) : 0.f;
  WarpAtomicAdd(loss_sum, static_cast<double>(l));
}

__global__ void ScreenGradientKernel(const std::int32_t* radii, const float* v_means2d, std::int64_t count, int width,
                                     int height, float* grad_accum, float* grad_count, float* max_radii) {
  const std::int64_t i = ThreadIndex();
  if (i < count) AccumulateScreenGradientAt(i, radii, v_means2d, width, height, grad_accum, grad_count, max_radii);
}

__global__ void GatherSampleKernel(std::uint64_t seed, const std::int32_t* candidates, std::int64_t candidate_count,
                                   std::int64_t samples, const float* identity, const std::int32_t* targets, int dim,
                                   std::int32_t* rows, float* sample_features, std::int32_t* sample_targets) {
  const std::int64_t j = ThreadIndex();
  if (j >= samples) return;
  const std::int32_t row = candidates[SampleIndex(seed, j, samples, candidate_count)];
  rows[j] = row;
  sample_targets[j] = targets[row];
  for (int d = 0; d < dim; ++d) sample_features[j * dim + d] = identity[static_cast<std::int64_t>(row) * dim + d];
}

__global__ void ScatterAddRowsKernel(const std::int32_t* rows, std::int64_t samples, const float* values, int dim,
                                     float* target) {
  const std::int64_t e = ThreadIndex();
  if (e >= samples * dim) return;
  const std::int64_t j = e / dim;
  atomicAdd(target + static_cast<std::int64_t>(rows[j]) * dim + e % dim, values[e]);
}

// One thread per 4-byte word (or byte, for rows of other lengths) of the output.
template <typename Word>
__global__ void GatherRowsKernel(const Word* in, Word* out, std::int64_t row_words, const std::int64_t* sources,
                                 const std::uint8_t* added, bool zero_added, std::int64_t rows) {
  const std::int64_t e = ThreadIndex();
  if (e >= rows * row_words) return;
  const std::int64_t j = e / row_words, w = e % row_words;
  out[e] = (zero_added && added[j]) ? Word(0) : in[sources[j] * row_words + w];
}

__global__ void SetRowsKernel(const std::int64_t* rows, std::int64_t count, const float* values, int dim,
                              float* target) {
  const std::int64_t e = ThreadIndex();
  if (e < count * dim) target[rows[e / dim] * dim + e % dim] = values[e];
}

struct AdamLaunch {
  AdamGroup groups[kMaxAdamGroups];
  std::int64_t ends[kMaxAdamGroups];  // inclusive prefix sums of the group sizes
  int count;
};

// One thread per element of all groups together.
__global__ void AdamGroupsKernel(AdamLaunch launch) {
  const std::int64_t t = ThreadIndex();
  std::int64_t start = 0;
  for (int g = 0; g < launch.count; ++g) {
    if (t < launch.ends[g]) {
      AdamGroupUpdateAt(launch.groups[g], t - start);
      return;
    }
    start = launch.ends[g];
  }
}

void SetDevice(core::Device device) { CCGS_CUDA_CHECK(cudaSetDevice(device.index)); }
void CheckLaunch() { CCGS_CUDA_CHECK(cudaGetLastError()); }

}  // namespace

void IdentityLossCuda(core::Device device, const float* features, std::int64_t count, const std::int32_t* targets,
                      const ClassifierBuffers& c, float scale, float* v_features, double* loss_sum,
                      IdentityLossWorkspace* ws) {
  SetDevice(device);
  ws->logit_grads.SetDevice(device);
  ws->logit_grads.Resize(static_cast<std::size_t>(count) * c.classes);
  IdentityLossKernel<<<Blocks(count), kThreads>>>(features, count, targets, c, scale, v_features,
                                                  ws->logit_grads.data(), loss_sum);
  if (c.v_weights || c.v_bias) {
    const unsigned blocks = static_cast<unsigned>((count + kRowsPerBlock - 1) / kRowsPerBlock);
    ClassifierGradientKernel<<<blocks, kThreads>>>(features, ws->logit_grads.data(), count, c);
  }
  CheckLaunch();
}

void PlaneLossCuda(core::Device device, const float* means, std::int64_t count, const float* points,
                   const float* normals, const std::uint8_t* valid, float scale, float* v_means, double* loss_sum) {
  SetDevice(device);
  PlaneLossKernel<<<Blocks(count), kThreads>>>(means, count, points, normals, valid, scale, v_means, loss_sum);
  CheckLaunch();
}

void DepthLossCuda(core::Device device, const float* depth, const float* alpha, const float* target,
                   std::int64_t count, float scale, float* v_depth, float* v_alpha, double* loss_sum) {
  SetDevice(device);
  DepthLossKernel<<<Blocks(count), kThreads>>>(depth, alpha, target, count, scale, v_depth, v_alpha, loss_sum);
  CheckLaunch();
}

void AccumulateScreenGradientsCuda(core::Device device, const std::int32_t* radii, const float* v_means2d,
                                   std::int64_t count, int width, int height, float* grad_accum, float* grad_count,
                                   float* max_radii) {
  SetDevice(device);
  ScreenGradientKernel<<<Blocks(count), kThreads>>>(radii, v_means2d, count, width, height, grad_accum, grad_count,
                                                    max_radii);
  CheckLaunch();
}

void GatherSampleCuda(core::Device device, std::uint64_t seed, const std::int32_t* candidates,
                      std::int64_t candidate_count, std::int64_t samples, const float* identity,
                      const std::int32_t* targets, int dim, std::int32_t* rows, float* sample_features,
                      std::int32_t* sample_targets) {
  SetDevice(device);
  GatherSampleKernel<<<Blocks(samples), kThreads>>>(seed, candidates, candidate_count, samples, identity, targets,
                                                    dim, rows, sample_features, sample_targets);
  CheckLaunch();
}

void ScatterAddRowsCuda(core::Device device, const std::int32_t* rows, std::int64_t samples, const float* values,
                        int dim, float* target) {
  SetDevice(device);
  ScatterAddRowsKernel<<<Blocks(samples * dim), kThreads>>>(rows, samples, values, dim, target);
  CheckLaunch();
}

void GatherRowsCuda(core::Device device, const void* in, void* out, std::size_t row_bytes,
                    const std::int64_t* sources, const std::uint8_t* added, bool zero_added, std::int64_t rows) {
  SetDevice(device);
  if (row_bytes % 4 == 0) {
    const std::int64_t words = static_cast<std::int64_t>(row_bytes / 4);
    GatherRowsKernel<std::uint32_t><<<Blocks(rows * words), kThreads>>>(
        static_cast<const std::uint32_t*>(in), static_cast<std::uint32_t*>(out), words, sources, added, zero_added,
        rows);
  } else {
    const std::int64_t bytes = static_cast<std::int64_t>(row_bytes);
    GatherRowsKernel<std::uint8_t><<<Blocks(rows * bytes), kThreads>>>(
        static_cast<const std::uint8_t*>(in), static_cast<std::uint8_t*>(out), bytes, sources, added, zero_added,
        rows);
  }
  CheckLaunch();
}

void SetRowsCuda(core::Device device, const std::int64_t* rows, std::int64_t count, const float* values, int dim,
                 float* target) {
  SetDevice(device);
  SetRowsKernel<<<Blocks(count * dim), kThreads>>>(rows, count, values, dim, target);
  CheckLaunch();
}

void AdamGroupsCuda(core::Device device, const AdamGroup* groups, int count) {
  SetDevice(device);
  AdamLaunch launch{};
  std::int64_t total = 0;
  for (int g = 0; g < count; ++g) {
    launch.groups[g] = groups[g];
    total += groups[g].count;
    launch.ends[g] = total;
  }
  launch.count = count;
  if (total == 0) return;
  AdamGroupsKernel<<<Blocks(total), kThreads>>>(launch);
  CheckLaunch();
}

}  // namespace ccgs::optim
