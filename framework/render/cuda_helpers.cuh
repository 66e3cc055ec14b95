// Helpers for CUDA translation units of the compute core (nvcc only): error checks that throw
// naming the call, launch sizes, and warp- and block-level sums before an atomic add.
#pragma once

#include <cuda_runtime.h>

#include <cstdint>

#include "framework/core/check.h"

#define CCGS_CUDA_CHECK(expr)                                                              \
  do {                                                                                     \
    const cudaError_t ccgs_cuda_error_ = (expr);                                           \
    CCGS_CHECK(ccgs_cuda_error_ == cudaSuccess,                                            \
               "CUDA error in " << #expr << ": " << cudaGetErrorString(ccgs_cuda_error_)); \
  } while (0)

namespace ccgs::render::cuda {

inline constexpr int kThreads = 256;  // threads per block of element-wise kernels

inline unsigned Blocks(std::int64_t n, int threads = kThreads) {
  return static_cast<unsigned>((n + threads - 1) / threads);
}

// Index of this thread in a 1D launch.
__device__ __forceinline__ std::int64_t ThreadIndex() {
  return static_cast<std::int64_t>(blockIdx.x) * blockDim.x + threadIdx.x;
}

template <typename T>
__device__ __forceinline__ T WarpSum(T v) {
  for (int offset = 16; offset > 0; offset >>= 1) v += __shfl_down_sync(0xffffffffu, v, offset);
  return v;
}

// Adds v of every thread of the block to *target with one atomic: a sum within each warp, then
// over the warps in shared memory (loss sums over an image would otherwise queue thousands of
// atomics on one address). Every thread of the block must call it, once per kernel.
template <typename T>
__device__ __forceinline__ void BlockAtomicAdd(T* target, T v) {
  __shared__ T warp_sums[32];
  const int lane = threadIdx.x & 31, warp = threadIdx.x >> 5;
  v = WarpSum(v);
  if (lane == 0) warp_sums[warp] = v;
  __syncthreads();
  if (warp == 0) {
    v = lane < static_cast<int>((blockDim.x + 31) >> 5) ? warp_sums[lane] : T(0);
    v = WarpSum(v);
    if (lane == 0) atomicAdd(target, v);
  }
}

}  // namespace ccgs::render::cuda
