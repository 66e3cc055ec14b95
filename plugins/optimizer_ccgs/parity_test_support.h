// What the optimiser's CPU-vs-CUDA tests share (training_ops_test.cc, loss_terms_test.cc, one test
// program): the skip when there is no GPU, seeded random inputs, a copy onto a device and the
// error measure the parity bounds are stated in.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "framework/core/device.h"
#include "framework/render/device_array.h"

// Skips the test when the build has no CUDA back end or the machine has no GPU.
#define CCGS_REQUIRE_GPU()                                                                      \
  do {                                                                                          \
    if (!::ccgs::core::CudaCompiledIn()) GTEST_SKIP() << "this build has no CUDA back end";     \
    if (::ccgs::core::CudaDeviceCount() == 0) GTEST_SKIP() << "no CUDA device on this machine";  \
  } while (0)

namespace ccgs::optim::testing {

inline std::vector<float> RandomFloats(std::size_t n, float lo, float hi, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  std::vector<float> v(n);
  for (float& x : v) x = u(rng);
  return v;
}

// `host` copied into an array on `device`.
template <typename T>
render::DeviceArray<T> On(core::Device device, const std::vector<T>& host) {
  render::DeviceArray<T> a(device);
  a.CopyFromHost(host);
  return a;
}

// Largest |a - b| relative to the largest |a| (the scale of the values compared).
inline double RelativeMaxError(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  double err = 0, scale = 1e-30;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
    err = std::max(err, static_cast<double>(std::abs(a[i] - b[i])));
    scale = std::max(scale, static_cast<double>(std::abs(a[i])));
  }
  return err / scale;
}

}  // namespace ccgs::optim::testing
