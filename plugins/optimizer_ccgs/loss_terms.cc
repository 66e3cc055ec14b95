#include "plugins/optimizer_ccgs/loss_terms.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <span>

#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "framework/render/device_array.h"
#include "framework/render/image_loss.h"
#include "plugins/optimizer_ccgs/dispatch.h"

namespace ccgs::optim {

#if defined(CCGS_OPTIM_CUDA)
void DepthLossCuda(core::Device, const float*, const float*, const float*, std::int64_t, float, float*, float*,
                   double*);
#endif

namespace {

// L_img = (1 - lambda) L1 + lambda D-SSIM of the rendered colour against the frame. The reference
// term: weight 1, and render::ImageLoss's gradient is already that of the mean over the pixels,
// so `scale` (1 / the pixel count) is what the op applies itself.
class ImageTerm final : public LossTerm {
 public:
  ImageTerm(double lambda, core::Device device)
      : LossTerm("image", 1.0, GradientSpace::kImage), lambda_(lambda), workspace_(device) {}
  const char* stage() const override { return "image_loss"; }
  RenderChannels channels() const override { return {.color = true}; }
  int sum_count() const override { return 2; }  // render::ImageLossSums
  double Normaliser(const LossStep& step) const override { return 3.0 * step.width * step.height; }
  void Accumulate(const LossStep& step, float, double* sums) override {
    static_assert(sizeof(render::ImageLossSums) == 2 * sizeof(double));
    render::ImageLossInputs image;
    image.width = step.width;
    image.height = step.height;
    image.channels = 3;
    image.rendered = step.color;
    image.target_bytes = step.target_rgb;
    render::ImageLoss(step.device, image, static_cast<float>(lambda_), step.v_color,
                      reinterpret_cast<render::ImageLossSums*>(sums), &workspace_);
  }
  double Value(const double* sums, double normaliser) const override {
    const double l1 = sums[0] / normaliser, ssim = Ssim(sums, normaliser);
    return (1 - lambda_) * l1 + lambda_ * (1 - ssim);
  }
  std::vector<std::pair<std::string, double>> Parts(const double* sums, double normaliser) const override {
    return {{"l1", sums[0] / normaliser}, {"ssim", Ssim(sums, normaliser)}};
  }
  std::size_t bytes() const override {
    return workspace_.moments.bytes() + workspace_.temp.bytes() + workspace_.blurred.bytes();
  }

 private:
  double Ssim(const double* sums, double normaliser) const { return lambda_ > 0 ? sums[1] / normaliser : 1.0; }
  double lambda_;
  render::ImageLossWorkspace workspace_;
};

// L_plane: mean |n . (x - p)| over the Gaussians with a plane.
class PlaneTerm final : public LossTerm {
 public:
  explicit PlaneTerm(double weight) : LossTerm("plane", weight, GradientSpace::kGaussian) {}
  const char* stage() const override { return "plane_loss"; }
  double Normaliser(const LossStep& step) const override { return static_cast<double>(step.plane_count); }
  void Accumulate(const LossStep& step, float scale, double* sums) override {
    PlaneLoss(step.device, step.means, step.count, step.plane_points, step.plane_normals, step.plane_valid, scale,
              step.v_means, sums);
  }
};

// L_2d: mean cross-entropy of the classified rendered identity against the consistent masks over
// the labelled pixels.
class Identity2dTerm final : public LossTerm {
 public:
  explicit Identity2dTerm(double weight) : LossTerm("l2d", weight, GradientSpace::kImage) {}
  const char* stage() const override { return "identity_loss"; }
  RenderChannels channels() const override { return {.features = true}; }
  double Normaliser(const LossStep& step) const override {
    return step.classes ? static_cast<double>(step.labelled_pixels) : 0.0;
  }
  void Accumulate(const LossStep& step, float scale, double* sums) override {
    IdentityLoss(step.device, step.features, static_cast<std::int64_t>(step.width) * step.height, step.classes,
                 step.classifier, scale, step.v_features, sums, step.identity_workspace);
  }
};

// L_3d: mean cross-entropy of the classified identities of a random sample of the labelled
// Gaussians (all of them when `samples` is 0 or exceeds their number) against their P^s classes.
class Identity3dTerm final : public LossTerm {
 public:
  Identity3dTerm(double weight, std::int64_t samples, core::Device device)
      : LossTerm("l3d", weight, GradientSpace::kGaussian),
        samples_(samples),
        rows_(device),
        targets_(device),
        features_(device),
        grads_(device) {}
  const char* stage() const override { return "identity_loss"; }
  double Normaliser(const LossStep& step) const override { return static_cast<double>(Samples(step)); }
  void Accumulate(const LossStep& step, float scale, double* sums) override {
    const std::int64_t samples = Samples(step);
    const int d = step.feature_dim;
    rows_.Resize(samples);
    targets_.Resize(samples);
    features_.Resize(samples * d);
    grads_.Resize(samples * d);
    const std::uint64_t seed = step.seed * 0x2545f4914f6cdd1dull + static_cast<std::uint64_t>(step.iteration);
    GatherSample(step.device, seed, step.candidates, step.candidate_count, samples, step.identity, step.targets, d,
                 rows_.data(), features_.data(), targets_.data());
    IdentityLoss(step.device, features_.data(), samples, targets_.data(), step.classifier, scale, grads_.data(), sums,
                 step.identity_workspace);
    ScatterAddRows(step.device, rows_.data(), samples, grads_.data(), d, step.v_identity);
  }
  std::size_t bytes() const override { return features_.bytes() + grads_.bytes() + rows_.bytes() + targets_.bytes(); }

 private:
  std::int64_t Samples(const LossStep& step) const {
    return samples_ == 0 ? step.candidate_count : std::min<std::int64_t>(step.candidate_count, samples_);
  }
  std::int64_t samples_;
  render::DeviceArray<std::int32_t> rows_, targets_;
  render::DeviceArray<float> features_, grads_;
};

// DepthLossAt over the [count] pixels of one view, its loss sum added to *loss_sum.
void DepthLoss(core::Device device, const float* depth, const float* alpha, const float* target, std::int64_t count,
               float scale, float* v_depth, float* v_alpha, double* loss_sum) {
  if (count <= 0) return;
  CCGS_RUN_ON_CUDA(device, DepthLossCuda(device, depth, alpha, target, count, scale, v_depth, v_alpha, loss_sum));
  std::mutex merge;
  core::ParallelForRange(count, 8192, [&](std::int64_t begin, std::int64_t end) {
    double local = 0;
    for (std::int64_t i = begin; i < end; ++i) local += DepthLossAt(i, depth, alpha, target, scale, v_depth, v_alpha);
    std::lock_guard<std::mutex> lock(merge);
    *loss_sum += local;
  });
}

// The frame's depth seen from its RGB camera (nearest sample through the depth camera's
// intrinsics, same pose), 0 where it has none; *valid receives the pixels with depth.
std::vector<float> DepthAtRgbPixels(const sdk::Frame& frame, std::int64_t* valid) {
  const sdk::Camera& c = frame.camera;
  std::vector<float> out(static_cast<std::size_t>(c.width) * c.height, 0.f);
  *valid = 0;
  if (frame.depth.empty()) return out;
  const sdk::Camera& dc = frame.depth_camera.width > 0 ? frame.depth_camera : frame.camera;
  const double sx = static_cast<double>(frame.depth.width) / dc.width, sy = static_cast<double>(frame.depth.height) / dc.height;
  for (int y = 0; y < c.height; ++y) {
    for (int x = 0; x < c.width; ++x) {
      const long u = std::lround((dc.fx * (x - c.cx) / c.fx + dc.cx) * sx);
      const long v = std::lround((dc.fy * (y - c.cy) / c.fy + dc.cy) * sy);
      if (u < 0 || v < 0 || u >= frame.depth.width || v >= frame.depth.height) continue;
      const float z = frame.depth.at(static_cast<int>(u), static_cast<int>(v))[0];
      if (!(z > 0.f) || !std::isfinite(z)) continue;
      out[static_cast<std::size_t>(y) * c.width + x] = z;
      ++*valid;
    }
  }
  return out;
}

// The depth loss: mean |D - z| over the pixels of the view where the frame has depth z, D the
// rendered expected depth (DepthLossAt). Views without depth are skipped.
class DepthTerm final : public LossTerm {
 public:
  DepthTerm(double weight, std::span<const sdk::Frame> frames, core::Device device)
      : LossTerm("depth", weight, GradientSpace::kImage) {
    for (const sdk::Frame& frame : frames) {
      std::int64_t valid = 0;
      const std::vector<float> depth = DepthAtRgbPixels(frame, &valid);
      targets_.emplace_back(device);
      if (valid > 0) targets_.back().CopyFromHost(depth);
      valid_.push_back(valid);
    }
  }
  const char* stage() const override { return "depth_loss"; }
  RenderChannels channels() const override { return {.depth = true}; }
  double Normaliser(const LossStep& step) const override { return static_cast<double>(valid_.at(step.view)); }
  void Accumulate(const LossStep& step, float scale, double* sums) override {
    DepthLoss(step.device, step.depth, step.alpha, targets_[step.view].data(),
              static_cast<std::int64_t>(step.width) * step.height, scale, step.v_depth, step.v_alpha, sums);
  }
  std::size_t bytes() const override {
    std::size_t total = 0;
    for (const auto& t : targets_) total += t.bytes();
    return total;
  }

 private:
  std::vector<render::DeviceArray<float>> targets_;  // per view [H, W] at the RGB camera, 0 = no depth
  std::vector<std::int64_t> valid_;                   // per view: pixels with depth
};

}  // namespace

std::vector<std::unique_ptr<LossTerm>> BuildLossTerms(const OptimizerOptions& options,
                                                      const sdk::OptimizationInput& input, core::Device device) {
  std::vector<std::unique_ptr<LossTerm>> terms;
  // The order is the order of the total's sum.
  // The geometry terms only where geometry trains.
  const bool geometry = options.train_geometry;
  if (geometry) terms.push_back(std::make_unique<ImageTerm>(options.lambda_dssim, device));
  if (geometry && options.plane_regularization && options.w_plane > 0)
    terms.push_back(std::make_unique<PlaneTerm>(options.w_plane));
  if (!input.masks.empty() && options.w_2d > 0) terms.push_back(std::make_unique<Identity2dTerm>(options.w_2d));
  if (options.w_3d > 0) terms.push_back(std::make_unique<Identity3dTerm>(options.w_3d, options.l3d_samples, device));
  const bool any_depth = std::any_of(input.frames.begin(), input.frames.end(),
                                     [](const sdk::Frame& f) { return !f.depth.empty(); });
  if (geometry && options.depth_weight > 0 && any_depth)
    terms.push_back(std::make_unique<DepthTerm>(options.depth_weight, input.frames, device));
  RenderChannels taken;
  for (const auto& term : terms) {
    const RenderChannels c = term->channels();
    CCGS_CHECK(!(c.color && taken.color) && !(c.features && taken.features) && !(c.depth && taken.depth),
               "loss term '" << term->name() << "' writes the gradient of a rendered channel another term writes");
    taken.color |= c.color;
    taken.features |= c.features;
    taken.depth |= c.depth;
  }
  return terms;
}

}  // namespace ccgs::optim
