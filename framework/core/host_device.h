// CCGS_HOST_DEVICE marks per-element maths that both the C++ compiler (CPU back ends) and nvcc
// (CUDA back ends) compile from one body, so the two back ends cannot drift apart.
#pragma once

#if defined(__CUDACC__)
#define CCGS_HOST_DEVICE __host__ __device__
#define CCGS_FORCE_INLINE __forceinline__
#else
#define CCGS_HOST_DEVICE
#define CCGS_FORCE_INLINE inline
#endif

// A function that inlines on both back ends.
#define CCGS_INLINE CCGS_HOST_DEVICE CCGS_FORCE_INLINE
