// The CUDA back end of the rasteriser (built when CUDA is): the same tile-based algorithm and
// per-element maths (*_impl.h) as the CPU back end, with a device radix sort of (tile, depth)
// keys and warp-level reduction of gradients before the atomic adds. All pointers are device
// pointers. Callers use render::Forward / render::Backward with a CUDA core::Device.
#pragma once

#include "framework/render/rasterizer.h"

namespace ccgs::render {

void ForwardCuda(core::Device device, const RenderCamera& camera, const GaussianParams& gaussians,
                 const RenderOptions& options, const RenderOutputs& outputs, ForwardState* state);

void BackwardCuda(const GaussianParams& gaussians, const ForwardState& state, const OutputGradients& output_gradients,
                  const GaussianGradients& gradients);

// Device pointers; the state was filled by ForwardCuda.
BlendWeightCost AddBlendWeightsCuda(const ForwardState& state, const std::int32_t* pixel_class,
                                    const ClassSlots& slots);

}  // namespace ccgs::render
