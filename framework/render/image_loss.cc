#include "framework/render/image_loss.h"

#include <algorithm>
#include <mutex>

#include "framework/core/check.h"
#include "framework/core/parallel_for.h"

namespace ccgs::render {

namespace {

// Blurs `planes` w x h planes of `in` into `out` (rows into `temp`, then columns). The same taps,
// zero padding and per-output summation order (k ascending) as BlurAt, so the
// results equal the CUDA back end's; the loops run k outermost so that the compiler vectorises
// along the row.
void BlurPlanes(const float* in, int w, int h, int planes, float* temp, float* out) {
  const std::int64_t rows = static_cast<std::int64_t>(planes) * h;
  core::ParallelForRange(rows, 16, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t r = begin; r < end; ++r) {
      const float* src = in + r * w;
      float* dst = temp + r * w;
      std::fill(dst, dst + w, 0.f);
      for (int k = -kSsimRadius; k <= kSsimRadius; ++k) {
        const float tap = SsimTap(k);
        const int x0 = std::max(0, -k), x1 = std::min(w, w - k);
        for (int x = x0; x < x1; ++x) dst[x] += tap * src[x + k];
      }
    }
  });
  core::ParallelForRange(rows, 16, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t r = begin; r < end; ++r) {
      const float* plane = temp + (r / h) * static_cast<std::int64_t>(w) * h;
      const int y = static_cast<int>(r % h);
      float* dst = out + r * w;
      std::fill(dst, dst + w, 0.f);
      for (int k = std::max(-kSsimRadius, -y); k <= std::min(kSsimRadius, h - 1 - y); ++k) {
        const float tap = SsimTap(k);
        const float* src = plane + static_cast<std::int64_t>(y + k) * w;
        for (int x = 0; x < w; ++x) dst[x] += tap * src[x];
      }
    }
  });
}

// Sum over [0, n) of body(begin, end), threaded.
template <typename Body>
double ParallelSum(std::int64_t n, const Body& body) {
  std::mutex merge;
  double total = 0;
  core::ParallelForRange(n, 8192, [&](std::int64_t begin, std::int64_t end) {
    const double local = body(begin, end);
    std::lock_guard<std::mutex> lock(merge);
    total += local;
  });
  return total;
}

}  // namespace

ImageLossInputs ImageLossInputsOf(const sdk::ImageView<float>& rendered, const sdk::ImageView<float>& target,
                                  const char* what) {
  CCGS_CHECK(rendered.width == target.width && rendered.height == target.height &&
                 rendered.channels == target.channels,
             what << ": images differ in shape (" << rendered.width << "x" << rendered.height << "x" << rendered.channels
                  << " vs " << target.width << "x" << target.height << "x" << target.channels << ")");
  ImageLossInputs in;
  in.width = rendered.width;
  in.height = rendered.height;
  in.channels = rendered.channels;
  in.rendered = rendered.pixels;
  in.target = target.pixels;
  return in;
}

void ImageLoss(core::Device device, const ImageLossInputs& in, float lambda, float* grad, ImageLossSums* sums,
               ImageLossWorkspace* ws) {
  CCGS_CHECK(in.width > 0 && in.height > 0 && in.channels > 0 && in.rendered && (in.target || in.target_bytes),
             "image loss: empty image or missing buffer (" << in.width << "x" << in.height << "x" << in.channels
                                                           << ")");
  CCGS_CHECK(lambda >= 0.f && lambda <= 1.f, "image loss: lambda " << lambda << " not in [0, 1]");
  CCGS_CHECK(sums && ws, "image loss: sums or workspace is null");
  if (device.is_cuda()) {
#if defined(CCGS_RENDER_CUDA)
    ImageLossCuda(device, in, lambda, grad, sums, ws);
    return;
#else
    CCGS_THROW("image loss: device " << device.ToString() << " requested but this build has no CUDA back end");
#endif
  }
  const std::int64_t n = in.count();
  const int w = in.width, h = in.height;
  const float* back = nullptr;
  if (lambda > 0.f) {
    for (auto* a : {&ws->moments, &ws->temp, &ws->blurred}) {
      a->SetDevice(device);
      a->Resize(static_cast<std::size_t>(n) * kSsimMoments);
    }
    float* moments = ws->moments.data();
    core::ParallelForRange(n, 8192, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t i = begin; i < end; ++i) WriteMomentsAt(in, i, moments);
    });
    BlurPlanes(moments, w, h, kSsimMoments * in.channels, ws->temp.data(), ws->blurred.data());
    // The partials overwrite the (no longer needed) moment planes, then are blurred in turn.
    const float scale = 1.f / static_cast<float>(n);
    const float* blurred = ws->blurred.data();
    sums->ssim += ParallelSum(n, [&](std::int64_t begin, std::int64_t end) {
      double local = 0;
      for (std::int64_t i = begin; i < end; ++i) local += WriteSsimPartialsAt(in, i, blurred, scale, moments);
      return local;
    });
    if (grad) {
      BlurPlanes(moments, w, h, kSsimPartials * in.channels, ws->temp.data(), ws->blurred.data());
      back = ws->blurred.data();
    }
  }
  const float l1_scale = (1.f - lambda) / static_cast<float>(n);
  sums->abs_difference += ParallelSum(n, [&](std::int64_t begin, std::int64_t end) {
    double local = 0;
    for (std::int64_t i = begin; i < end; ++i) local += WriteImageLossGradientAt(in, i, back, l1_scale, lambda, grad);
    return local;
  });
}

}  // namespace ccgs::render
