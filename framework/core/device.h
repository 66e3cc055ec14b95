// Where compute runs: a tiny value type, chosen in one place (ParseDevice / ResolveDevice).
#pragma once

#include <string>

namespace ccgs::core {

enum class DeviceType { kCpu, kCuda };

struct Device {
  DeviceType type = DeviceType::kCpu;
  int index = 0;
  bool is_cuda() const { return type == DeviceType::kCuda; }
  std::string ToString() const;
};

// Whether this build contains the CUDA back end.
bool CudaCompiledIn();
// Number of usable CUDA devices (0 without CUDA or without a GPU).
int CudaDeviceCount();
// Name of CUDA device `index`, empty when there is none.
std::string CudaDeviceName(int index = 0);

// "cpu", "cuda", "cuda:1" or "auto" (CUDA when a usable GPU is present). Throws on anything else
// or on "cuda" without a usable GPU, naming the value.
Device ResolveDevice(const std::string& spec);

}  // namespace ccgs::core
