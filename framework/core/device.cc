#include "framework/core/device.h"

#include "framework/core/check.h"

#if defined(CCGS_HAVE_CUDA)
#include <cuda_runtime_api.h>
#endif

namespace ccgs::core {

std::string Device::ToString() const {
  return type == DeviceType::kCpu ? "cpu" : "cuda:" + std::to_string(index);
}

bool CudaCompiledIn() {
#if defined(CCGS_HAVE_CUDA)
  return true;
#else
  return false;
#endif
}

int CudaDeviceCount() {
#if defined(CCGS_HAVE_CUDA)
  int count = 0;
  if (cudaGetDeviceCount(&count) != cudaSuccess) {
    cudaGetLastError();  // clear the sticky "no device" error
    return 0;
  }
  return count;
#else
  return 0;
#endif
}

std::string CudaDeviceName(int index) {
#if defined(CCGS_HAVE_CUDA)
  if (index >= CudaDeviceCount()) return "";
  cudaDeviceProp prop{};
  if (cudaGetDeviceProperties(&prop, index) != cudaSuccess) return "";
  return prop.name;
#else
  (void)index;
  return "";
#endif
}

Device ResolveDevice(const std::string& spec) {
  if (spec == "cpu") return Device{DeviceType::kCpu, 0};
  if (spec == "auto") return CudaDeviceCount() > 0 ? Device{DeviceType::kCuda, 0} : Device{DeviceType::kCpu, 0};
  if (spec.rfind("cuda", 0) == 0) {
    int index = 0;
    if (spec.size() > 4) {
      CCGS_CHECK_INPUT(spec[4] == ':' && spec.size() > 5 &&
                           spec.find_first_not_of("0123456789", 5) == std::string::npos,
                       "device '" << spec << "': expected cpu, cuda, cuda:N or auto");
      index = std::stoi(spec.substr(5));
    }
    CCGS_CHECK_INPUT(CudaCompiledIn(), "device '" << spec << "': this build has no CUDA back end");
    CCGS_CHECK_INPUT(index < CudaDeviceCount(), "device '" << spec << "': no usable CUDA device (found "
                                                           << CudaDeviceCount() << ")");
    return Device{DeviceType::kCuda, index};
  }
  CCGS_CHECK_INPUT(false, "device '" << spec << "': expected cpu, cuda, cuda:N or auto");
  return Device{};
}

}  // namespace ccgs::core
