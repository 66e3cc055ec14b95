// Device copies of host arrays, keyed by the host vector they mirror: the CUDA trainer keeps the
// optimiser state in these while it trains and brings it back to the host arrays for
// densification and the final field (the CPU trainer works on the host arrays themselves).
#pragma once

#include <cstddef>
#include <vector>

#include "framework/core/check.h"
#include "framework/render/device_array.h"
#include "plugins/optimizer_ccgs/training_ops.h"

namespace ccgs::optim {

class DeviceMirror {
 public:
  explicit DeviceMirror(core::Device device = {}) : device_(device) {}

  // Copies `host` to its device copy (created or grown as needed); returns the device pointer.
  template <typename T>
  T* Upload(const std::vector<T>& host) {
    Entry& e = Find(&host, true);
    e.bytes.Resize(host.size() * sizeof(T));
    if (!host.empty()) render::CopyDeviceBytes(e.bytes.data(), device_, host.data(), core::Device{}, host.size() * sizeof(T));
    e.count = host.size();
    return reinterpret_cast<T*>(e.bytes.data());
  }
  // The device copy of `host` (uploaded before).
  template <typename T>
  T* Of(const std::vector<T>& host) {
    return reinterpret_cast<T*>(Find(&host, false).bytes.data());
  }
  // Copies the device copy of `source` into *out (resized to the copy's length).
  template <typename T>
  void CopyToHost(const std::vector<T>& source, std::vector<T>* out) {
    Entry& e = Find(&source, false);
    out->resize(e.count);
    if (e.count > 0) render::CopyDeviceBytes(out->data(), core::Device{}, e.bytes.data(), device_, e.count * sizeof(T));
  }
  // Brings the device copy back into `host` itself.
  template <typename T>
  void Download(std::vector<T>* host) {
    CopyToHost(*host, host);
  }
  // Replaces the device copy of `host` by `rows` rows of `stride` elements gathered from it with
  // GatherRows (sources and added in device memory).
  template <typename T>
  void GatherRowsOf(const std::vector<T>& host, int stride, bool zero_added, const std::int64_t* sources,
                    const std::uint8_t* added, std::int64_t rows) {
    Entry& e = Find(&host, false);
    render::DeviceArray<unsigned char> out(device_);
    out.Resize(static_cast<std::size_t>(rows) * stride * sizeof(T));
    GatherRows(device_, e.bytes.data(), out.data(), stride * sizeof(T), sources, added, zero_added, rows);
    e.bytes = std::move(out);
    e.count = static_cast<std::size_t>(rows) * stride;
  }
  std::size_t bytes() const {
    std::size_t total = 0;
    for (const Entry& e : entries_) total += e.bytes.bytes();
    return total;
  }

 private:
  struct Entry {
    const void* key = nullptr;
    render::DeviceArray<unsigned char> bytes;
    std::size_t count = 0;  // elements
  };
  Entry& Find(const void* key, bool create) {
    for (Entry& e : entries_) {
      if (e.key == key) return e;
    }
    CCGS_CHECK(create, "device mirror: an array was read before it was uploaded");
    entries_.push_back(Entry{key, render::DeviceArray<unsigned char>(device_), 0});
    return entries_.back();
  }

  core::Device device_;
  std::vector<Entry> entries_;
};

}  // namespace ccgs::optim
