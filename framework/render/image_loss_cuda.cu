// CUDA kernels of the image loss: one thread per element for the moments, partials and gradient,
// one per output value for each blur pass; sums reduced within a warp before one atomic add.
#include "framework/render/cuda_helpers.cuh"
#include "framework/render/image_loss.h"

namespace ccgs::render {

namespace {

using cuda::Blocks;
using cuda::kThreads;
using cuda::ThreadIndex;

__global__ void MomentsKernel(ImageLossInputs in, float* moments) {
  const std::int64_t i = ThreadIndex();
  if (i < in.count()) WriteMomentsAt(in, i, moments);
}

__global__ void BlurRowsKernel(const float* in, int w, std::int64_t values, float* out) {
  const std::int64_t i = ThreadIndex();
  if (i < values) out[i] = BlurAt(in + (i / w) * w, w, static_cast<int>(i % w), 1);
}

__global__ void BlurColumnsKernel(const float* in, int w, int h, std::int64_t values, float* out) {
  const std::int64_t i = ThreadIndex();
  if (i >= values) return;
  const std::int64_t plane = static_cast<std::int64_t>(w) * h;
  const std::int64_t within = i % plane;
  out[i] = BlurAt(in + (i / plane) * plane + within % w, h, static_cast<int>(within / w), w);
}

__global__ void PartialsKernel(ImageLossInputs in, const float* blurred, float scale, float* partials, double* ssim_sum) {
  const std::int64_t i = ThreadIndex();
  const float s = i < in.count() ? WriteSsimPartialsAt(in, i, blurred, scale, partials) : 0.f;
  cuda::WarpAtomicAdd(ssim_sum, static_cast<double>(s));
}

__global__ void GradientKernel(ImageLossInputs in, const float* back, float l1_scale, float ssim_scale, float* grad,
                               double* abs_sum) {
  const std::int64_t i = ThreadIndex();
  const float d = i < in.count() ? WriteImageLossGradientAt(in, i, back, l1_scale, ssim_scale, grad) : 0.f;
  cuda::WarpAtomicAdd(abs_sum, static_cast<double>(d));
}

void BlurPlanesCuda(const float* in, int w, int h, int planes, float* temp, float* out) {
  const std::int64_t values = static_cast<std::int64_t>(planes) * w * h;
  BlurRowsKernel<<<Blocks(values), kThreads>>>(in, w, values, temp);
  BlurColumnsKernel<<<Blocks(values), kThreads>>>(temp, w, h, values, out);
}

}  // namespace

void ImageLossCuda(core::Device device, const ImageLossInputs& in, float lambda, float* grad, ImageLossSums* sums,
                   ImageLossWorkspace* ws) {
  CCGS_CUDA_CHECK(cudaSetDevice(device.index));
  const std::int64_t n = in.count();
  const float* back = nullptr;
  if (lambda > 0.f) {
    for (auto* a : {&ws->moments, &ws->temp, &ws->blurred}) {
      a->SetDevice(device);
      a->Resize(static_cast<std::size_t>(n) * kSsimMoments);
    }
    MomentsKernel<<<Blocks(n), kThreads>>>(in, ws->moments.data());
    BlurPlanesCuda(ws->moments.data(), in.width, in.height, kSsimMoments * in.channels, ws->temp.data(),
                   ws->blurred.data());
    PartialsKernel<<<Blocks(n), kThreads>>>(in, ws->blurred.data(), 1.f / static_cast<float>(n), ws->moments.data(),
                                            &sums->ssim);
    if (grad) {
      BlurPlanesCuda(ws->moments.data(), in.width, in.height, kSsimPartials * in.channels, ws->temp.data(),
                     ws->blurred.data());
      back = ws->blurred.data();
    }
  }
  GradientKernel<<<Blocks(n), kThreads>>>(in, back, (1.f - lambda) / static_cast<float>(n), lambda, grad,
                                          &sums->abs_difference);
  CCGS_CUDA_CHECK(cudaGetLastError());
}

}  // namespace ccgs::render
