// An owned, growable array in the memory of one core::Device (host memory for the CPU back end,
// device memory for CUDA). Render state and optimiser buffers use it so that steady-state
// iterations reuse their allocations: Resize only reallocates when the array must grow.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "framework/core/device.h"

namespace ccgs::render {

// Raw memory of a device. Allocate returns 64-byte aligned memory; Copy works between any two
// devices (host <-> CUDA, CUDA <-> CUDA, host <-> host).
void* AllocateDeviceBytes(core::Device device, std::size_t bytes);
void FreeDeviceBytes(core::Device device, void* pointer, std::size_t bytes);
// CUDA memory held through AllocateDeviceBytes (every DeviceArray) now, and the most held since the
// start or the last reset: the GPU memory figure benchmarks report (the CUDA context not included).
std::int64_t CudaBytesInUse();
std::int64_t CudaPeakBytes();
void ResetCudaPeakBytes();
void CopyDeviceBytes(void* dst, core::Device dst_device, const void* src, core::Device src_device,
               std::size_t bytes);
void ZeroDeviceBytes(core::Device device, void* pointer, std::size_t bytes);
// Waits until the device has finished all work queued so far (a no-op on the CPU), e.g. before
// reading a clock.
void SynchronizeDevice(core::Device device);

template <typename T>
class DeviceArray {
 public:
  DeviceArray() = default;
  explicit DeviceArray(core::Device device) : device_(device) {}
  DeviceArray(const DeviceArray&) = delete;
  DeviceArray& operator=(const DeviceArray&) = delete;
  DeviceArray(DeviceArray&& other) noexcept { Swap(other); }
  DeviceArray& operator=(DeviceArray&& other) noexcept {
    if (this != &other) {
      Release();
      Swap(other);
    }
    return *this;
  }
  ~DeviceArray() { Release(); }

  // Moves the array to another device (its contents are dropped).
  void SetDevice(core::Device device) {
    if (device.type != device_.type || device.index != device_.index) {
      Release();
      device_ = device;
    }
  }
  // Sets the size; contents are unspecified after growth (kept when shrinking or equal). The first
  // allocation is exact; an array that must grow again gets 50% headroom, so that sizes which
  // drift upwards (tile lists as Gaussians move) settle after a few reallocations.
  void Resize(std::size_t size) {
    if (size > capacity_) {
      const std::size_t capacity = capacity_ == 0 ? size : std::max(size, capacity_ + capacity_ / 2);
      Release();
      data_ = static_cast<T*>(AllocateDeviceBytes(device_, capacity * sizeof(T)));
      capacity_ = capacity;
    }
    size_ = size;
  }
  void SetZero() {
    if (size_ > 0) ZeroDeviceBytes(device_, data_, size_ * sizeof(T));
  }
  void Release() {
    if (data_) FreeDeviceBytes(device_, data_, capacity_ * sizeof(T));
    data_ = nullptr;
    size_ = capacity_ = 0;
  }

  void CopyFromHost(const T* source, std::size_t size) {
    Resize(size);
    if (size > 0) CopyDeviceBytes(data_, device_, source, core::Device{}, size * sizeof(T));
  }
  void CopyFromHost(const std::vector<T>& source) { CopyFromHost(source.data(), source.size()); }
  std::vector<T> ToHost() const {
    std::vector<T> out(size_);
    if (size_ > 0) CopyDeviceBytes(out.data(), core::Device{}, data_, device_, size_ * sizeof(T));
    return out;
  }

  T* data() { return data_; }
  const T* data() const { return data_; }
  std::size_t size() const { return size_; }
  std::size_t capacity() const { return capacity_; }
  bool empty() const { return size_ == 0; }
  core::Device device() const { return device_; }
  std::size_t bytes() const { return capacity_ * sizeof(T); }

 private:
  void Swap(DeviceArray& other) noexcept {
    std::swap(device_, other.device_);
    std::swap(data_, other.data_);
    std::swap(size_, other.size_);
    std::swap(capacity_, other.capacity_);
  }

  core::Device device_{};
  T* data_ = nullptr;
  std::size_t size_ = 0;
  std::size_t capacity_ = 0;
};

}  // namespace ccgs::render
