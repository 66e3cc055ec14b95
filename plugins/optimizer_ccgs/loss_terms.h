// The terms of the optimiser's loss behind one interface. A term has a name, a weight, the space
// its gradient lives in (image space: per pixel of the rendered view, before the rasteriser
// backward; Gaussian space: per Gaussian, after it), the rendered channels it reads, and the
// count its sum is divided by (its normaliser). Its per-element maths lives in an *_impl.h header
// (CCGS_HOST_DEVICE), one body for the CPU and CUDA back ends, dispatched on the step's device.
//
// The trainer asks BuildLossTerms for the active terms, renders what they read, and for every
// term with a non-zero normaliser calls Accumulate with scale = weight / normaliser: the weight is
// applied there and nowhere else. total = sum over the terms of weight * value, and each term's
// value is logged under its name.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "ccgs/sdk/gaussian_optimizer.h"
#include "framework/core/device.h"
#include "plugins/optimizer_ccgs/optimizer_options.h"
#include "plugins/optimizer_ccgs/training_ops.h"

namespace ccgs::optim {

enum class GradientSpace {
  kImage,     // adds to the gradients of the rendered outputs (before render::Backward)
  kGaussian,  // adds to the gradients of the Gaussian parameters (after render::Backward)
};

// Rendered outputs a term reads. Colour and identity features are always rendered; the image-space
// gradient of each channel is written by the one term that declares it (BuildLossTerms checks
// that no two do), so a channel no term declares gets no gradient.
struct RenderChannels {
  bool color = false;     // reads the colour, writes its gradient
  bool features = false;  // reads the identity features, writes their gradient
  bool depth = false;     // reads the alpha-weighted depth and the alpha, writes both gradients
};

// One training step as the terms see it. Every pointer is in the memory of `device`.
struct LossStep {
  core::Device device;
  int view = 0;  // index of the training frame rendered
  int iteration = 0;
  std::uint64_t seed = 0;  // the run's seed

  // The rendered view ([H, W, C], channels innermost) and its targets.
  int width = 0, height = 0;
  int feature_dim = 0;             // D
  const float* color = nullptr;    // [H, W, 3]
  const float* features = nullptr; // [H, W, D]
  const float* depth = nullptr;    // [H, W] alpha-weighted camera z (when a term reads depth)
  const float* alpha = nullptr;    // [H, W] (when a term reads depth)
  const std::uint8_t* target_rgb = nullptr;  // [H, W, 3]
  const std::int32_t* classes = nullptr;     // [H, W] class index, -1 = ignore; null without masks
  std::int64_t labelled_pixels = 0;          // pixels with a class >= 0
  // Image-space gradients (overwritten by the term that declares the channel).
  float* v_color = nullptr;
  float* v_features = nullptr;
  float* v_depth = nullptr;
  float* v_alpha = nullptr;

  // The Gaussians.
  std::int64_t count = 0;  // N
  const float* means = nullptr;                 // [N, 3]
  const float* identity = nullptr;              // [N, D]
  const std::int32_t* targets = nullptr;        // [N] class of each Gaussian's P^s label, -1 = none
  const std::int32_t* candidates = nullptr;     // [candidate_count] Gaussians with a class
  std::int64_t candidate_count = 0;
  const float* plane_points = nullptr;          // [N, 3]
  const float* plane_normals = nullptr;         // [N, 3]
  const std::uint8_t* plane_valid = nullptr;    // [N]
  std::int64_t plane_count = 0;                 // Gaussians with a plane
  // Gaussian-space gradients (added to; the rasteriser backward has written them).
  float* v_means = nullptr;     // [N, 3]
  float* v_identity = nullptr;  // [N, D]
  // The identity classifier with its gradients (zeroed before the terms, added to).
  ClassifierBuffers classifier;
  // Scratch shared by the terms that score identities.
  IdentityLossWorkspace* identity_workspace = nullptr;
};

class LossTerm {
 public:
  LossTerm(std::string name, double weight, GradientSpace space) : name_(std::move(name)), weight_(weight), space_(space) {}
  virtual ~LossTerm() = default;
  LossTerm(const LossTerm&) = delete;
  LossTerm& operator=(const LossTerm&) = delete;

  // The name its value is logged under (progress figures; the summary's "loss_<name>").
  const std::string& name() const { return name_; }
  double weight() const { return weight_; }
  GradientSpace space() const { return space_; }
  // The profile stage its time is added to.
  virtual const char* stage() const = 0;
  virtual RenderChannels channels() const { return {}; }
  // Device-side sums it adds to per step (LossStep::Accumulate's `sums`), 1 unless it keeps parts.
  virtual int sum_count() const { return 1; }

  // What this step's sums are divided by; 0 = nothing to add this step (the term is skipped and
  // the image-space channels it declares get zero gradients).
  virtual double Normaliser(const LossStep& step) const = 0;
  // Adds the unscaled sum(s) to sums[0 .. sum_count()) (device memory) and scale * the sum's
  // gradient to the step's gradient buffers.
  virtual void Accumulate(const LossStep& step, float scale, double* sums) = 0;
  // The term's value from its sums read back to the host: by default the mean sums[0] / normaliser.
  virtual double Value(const double* sums, double normaliser) const { return sums[0] / normaliser; }
  // Named parts of the value besides the value itself (the image loss: l1 and ssim).
  virtual std::vector<std::pair<std::string, double>> Parts(const double* sums, double normaliser) const { return {}; }
  // Bytes it holds on the device (per-view targets, scratch).
  virtual std::size_t bytes() const { return 0; }

 private:
  std::string name_;
  double weight_;
  GradientSpace space_;
};

// The active terms of `options` over `input`, their buffers on `device`: L_img (always), then
// L_plane, L_2d, L_3d and the depth loss where their weights are positive and their inputs exist.
// With options.train_geometry false only L_2d and L_3d (the terms that move no geometry).
// Throws ccgs::Error if two terms declare the same image-space channel.
std::vector<std::unique_ptr<LossTerm>> BuildLossTerms(const OptimizerOptions& options,
                                                      const sdk::OptimizationInput& input, core::Device device);

}  // namespace ccgs::optim
