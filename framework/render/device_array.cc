#include "framework/render/device_array.h"

#include <atomic>
#include <cstring>
#include <new>

#include "framework/core/check.h"

#if defined(CCGS_HAVE_CUDA)
#include <cuda_runtime_api.h>
#endif

namespace ccgs::render {
namespace {

constexpr std::align_val_t kHostAlignment{64};

// CUDA memory held through these functions (every DeviceArray), now and at most.
std::atomic<std::int64_t> g_cuda_bytes{0};
std::atomic<std::int64_t> g_cuda_peak_bytes{0};

void CountCudaBytes(std::int64_t delta) {
  const std::int64_t now = g_cuda_bytes.fetch_add(delta) + delta;
  std::int64_t peak = g_cuda_peak_bytes.load();
  while (now > peak && !g_cuda_peak_bytes.compare_exchange_weak(peak, now)) {
  }
}

#if defined(CCGS_HAVE_CUDA)
void CheckCuda(cudaError_t error, const char* what, std::size_t bytes) {
  CCGS_CHECK(error == cudaSuccess, "CUDA " << what << " of " << bytes << " bytes failed: "
                                           << cudaGetErrorString(error));
}
#endif

#if !defined(CCGS_HAVE_CUDA)
[[noreturn]] void NoCuda() { CCGS_THROW("CUDA memory requested but this build has no CUDA back end"); }
#endif

}  // namespace

void* AllocateDeviceBytes(core::Device device, std::size_t bytes) {
  if (bytes == 0) bytes = 1;
  if (!device.is_cuda()) return ::operator new(bytes, kHostAlignment);
#if defined(CCGS_HAVE_CUDA)
  CheckCuda(cudaSetDevice(device.index), "set device", bytes);
  void* p = nullptr;
  CheckCuda(cudaMalloc(&p, bytes), "allocation", bytes);
  CountCudaBytes(static_cast<std::int64_t>(bytes));
  return p;
#else
  NoCuda();
#endif
}

void FreeDeviceBytes(core::Device device, void* pointer, std::size_t bytes) {
  if (!pointer) return;
  if (!device.is_cuda()) {
    ::operator delete(pointer, kHostAlignment);
    return;
  }
#if defined(CCGS_HAVE_CUDA)
  cudaFree(pointer);  // no throw from destructors
  CountCudaBytes(-static_cast<std::int64_t>(bytes == 0 ? 1 : bytes));
#endif
}

std::int64_t CudaBytesInUse() { return g_cuda_bytes.load(); }
std::int64_t CudaPeakBytes() { return g_cuda_peak_bytes.load(); }
void ResetCudaPeakBytes() { g_cuda_peak_bytes.store(g_cuda_bytes.load()); }

void CopyDeviceBytes(void* dst, core::Device dst_device, const void* src, core::Device src_device,
               std::size_t bytes) {
  if (bytes == 0) return;
  if (!dst_device.is_cuda() && !src_device.is_cuda()) {
    std::memcpy(dst, src, bytes);
    return;
  }
#if defined(CCGS_HAVE_CUDA)
  const cudaMemcpyKind kind = dst_device.is_cuda()
                                  ? (src_device.is_cuda() ? cudaMemcpyDeviceToDevice : cudaMemcpyHostToDevice)
                                  : cudaMemcpyDeviceToHost;
  CheckCuda(cudaMemcpy(dst, src, bytes, kind), "copy", bytes);
#else
  NoCuda();
#endif
}

void ZeroDeviceBytes(core::Device device, void* pointer, std::size_t bytes) {
  if (!device.is_cuda()) {
    std::memset(pointer, 0, bytes);
    return;
  }
#if defined(CCGS_HAVE_CUDA)
  CheckCuda(cudaMemset(pointer, 0, bytes), "memset", bytes);
#else
  NoCuda();
#endif
}

void SynchronizeDevice(core::Device device) {
  if (!device.is_cuda()) return;
#if defined(CCGS_HAVE_CUDA)
  CheckCuda(cudaSetDevice(device.index), "set device", 0);
  CheckCuda(cudaDeviceSynchronize(), "synchronise", 0);
#else
  NoCuda();
#endif
}

}  // namespace ccgs::render
