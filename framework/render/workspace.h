// The scratch a back end keeps in ForwardState between calls, so that steady-state iterations
// reuse their buffers (no allocation, no page faults): the CUDA sort buffers, for both back ends
// the per-Gaussian gradient sums of the backward pass, and the CPU tile lists Forward builds and
// Backward blends over again. Internal to framework/render.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "framework/render/device_array.h"
#include "framework/render/rasterizer.h"

namespace ccgs::render {

template <typename T>
struct CpuTileLists;  // rasterizer_cpu.cc

struct RenderWorkspace {
  explicit RenderWorkspace(core::Device device)
      : offsets(device), keys(device), keys_sorted(device), ids_unsorted(device), temp(device),
        blend_sums(device) {}
  core::Device device() const { return offsets.device(); }

  DeviceArray<std::int32_t> offsets;       // [N] inclusive prefix sum of tiles_touched (CUDA)
  DeviceArray<std::uint64_t> keys;         // [M] (tile << 32) | depth bits, Gaussian order (CUDA)
  DeviceArray<std::uint64_t> keys_sorted;  // [M] (CUDA)
  DeviceArray<std::int32_t> ids_unsorted;  // [M] (CUDA)
  DeviceArray<unsigned char> temp;         // CUB scratch (CUDA)
  // Backward sums over pixels, one row per Gaussian (BlendGradientSums) (CUDA).
  DeviceArray<float> blend_sums;
  // CPU: one slab of backward sums per concurrently running chunk of tiles (the same rows),
  // reduced into the first after the blend, so tiles never add atomically.
  std::vector<std::unique_ptr<std::vector<float>>> cpu_slabs;
  // CPU: every tile's gathered list and 4x4 sub-block lists as the last Forward built them, so
  // that Backward of the same state does not build them again. One per scalar type of the state
  // (double states exist for the finite-difference tests).
  std::shared_ptr<CpuTileLists<float>> cpu_tile_lists;
  std::shared_ptr<CpuTileLists<double>> cpu_tile_lists_double;
  // CPU: the per-tile class sums of the last AddBlendWeights (the lift's vote), reused.
  std::vector<std::vector<ClassWeight>> cpu_class_weights;
};

// The state's workspace, created (or recreated) on the state's device.
inline RenderWorkspace& EnsureWorkspace(ForwardState* state) {
  const core::Device d = state->device;
  if (!state->workspace || state->workspace->device().type != d.type || state->workspace->device().index != d.index)
    state->workspace = std::make_shared<RenderWorkspace>(d);
  return *state->workspace;
}

}  // namespace ccgs::render
