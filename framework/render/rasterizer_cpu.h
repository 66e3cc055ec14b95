// The CPU back end of the rasteriser (threaded over tiles with core::ParallelFor), for float and,
// for finite-difference tests, double. Callers use render::Forward / render::Backward; this header
// exists for the back-end dispatch and the tests.
#pragma once

#include "framework/render/rasterizer.h"

namespace ccgs::render {

// Both expect checked inputs (render::Forward checks them) and host pointers.
template <typename T>
void ForwardCpu(const RenderCamera& camera, const GaussianParamsT<T>& gaussians, const RenderOptions& options,
                const RenderOutputsT<T>& outputs, ForwardStateT<T>* state);

template <typename T>
void BackwardCpu(const GaussianParamsT<T>& gaussians, const ForwardStateT<T>& state,
                 const OutputGradientsT<T>& output_gradients, const GaussianGradientsT<T>& gradients);

// The CPU form of AddBlendWeights (host pointers, a CPU state).
BlendWeightCost AddBlendWeightsCpu(const ForwardState& state, const std::int32_t* pixel_class,
                                   const ClassSlots& slots);

// Points the state at `device`, records what Forward was called with and sizes the per-Gaussian
// and per-pixel arrays (tile lists are sized by the back end once it knows their length).
template <typename T>
void PrepareForwardState(core::Device device, const RenderCamera& camera, const GaussianParamsT<T>& gaussians,
                         const RenderOptions& options, ForwardStateT<T>* state);

// Checks shared by every back end (throw naming the field).
template <typename T>
void CheckForwardInputs(const RenderCamera& camera, const GaussianParamsT<T>& gaussians,
                        const RenderOptions& options);
template <typename T>
void CheckBackwardInputs(const GaussianParamsT<T>& gaussians, const ForwardStateT<T>& state);

}  // namespace ccgs::render
