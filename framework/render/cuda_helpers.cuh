// Helpers for CUDA translation units of the compute core (nvcc only): error checks that throw
// naming the call, launch sizes, and warp-level sums before an atomic add.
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

// Adds v of every thread of the warp to *target with one atomic (all 32 lanes must call it).
template <typename T>
__device__ __forceinline__ void WarpAtomicAdd(T* target, T v) {
  v = WarpSum(v);
  if ((threadIdx.x & 31) == 0) atomicAdd(target, v);
}

}  // namespace ccgs::render::cuda
