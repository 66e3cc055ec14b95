// The per-Gaussian vote slots both back ends add blend weights into (render::AddBlendWeights): a
// Gaussian keeps its first `slots` pixel classes in a row of its own, each with the weight summed
// for it; the weight of any later class goes to the Gaussian's `other` sum. One body for the CPU
// merge (plain loads and adds) and the CUDA kernel (atomic compare-and-swap and add): `Ops` gives
// Load, CompareExchange (returns the value before) and Add.
#pragma once

#include <cstdint>

#include "framework/core/host_device.h"

namespace ccgs::render {

inline constexpr std::int32_t kFreeClassSlot = -1;

// Adds weight w of pixel class `cls` (>= 0) to the Gaussian whose slot row is label[0, slots),
// weight[0, slots) and whose overflow sum is *other.
template <typename Ops>
CCGS_HOST_DEVICE inline void AddToClassSlots(std::int32_t* label, float* weight, float* other, int slots,
                                             std::int32_t cls, float w, Ops ops) {
  for (int s = 0; s < slots; ++s) {
    std::int32_t held = ops.Load(label + s);
    if (held == kFreeClassSlot) {
      const std::int32_t before = ops.CompareExchange(label + s, kFreeClassSlot, cls);
      held = before == kFreeClassSlot ? cls : before;  // taken now, or by another thread meanwhile
    }
    if (held == cls) {
      ops.Add(weight + s, w);
      return;
    }
  }
  ops.Add(other, w);
}

// The operations of one thread that owns the rows it adds to (the CPU merge).
struct PlainSlotOps {
  CCGS_HOST_DEVICE std::int32_t Load(const std::int32_t* p) const { return *p; }
  CCGS_HOST_DEVICE std::int32_t CompareExchange(std::int32_t* p, std::int32_t expected, std::int32_t desired) const {
    const std::int32_t before = *p;
    if (before == expected) *p = desired;
    return before;
  }
  CCGS_HOST_DEVICE void Add(float* p, float v) const { *p += v; }
};

}  // namespace ccgs::render
