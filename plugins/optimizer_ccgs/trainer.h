// The CCGS optimisation loop, one iteration at a time: render a training view, L_img + L_2d on the
// rendered colour and identity features, L_3d on the Gaussians' own identities, L_plane on their
// centres, backward through the rasteriser, Adam on every parameter group, and the schedules (SH
// degree, plane refits, densification, opacity resets). The arithmetic is in shared *_impl.h
// headers and the rasteriser's back ends; this class holds the state on the host (the CPU back
// end). RunOptimization picks the back end from options.device.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "ccgs/sdk/gaussian_optimizer.h"
#include "framework/core/device.h"
#include "framework/render/rasterizer.h"
#include "plugins/optimizer_ccgs/densify.h"
#include "plugins/optimizer_ccgs/gaussian_state.h"
#include "plugins/optimizer_ccgs/losses.h"
#include "plugins/optimizer_ccgs/optimizer_options.h"

namespace ccgs::optim {

struct IterationLosses {
  double total = 0;  // L_img + w_plane L_plane + w_2d L_2d + w_3d L_3d
  double image = 0;  // L_img
  double l1 = 0;
  double ssim = 0;
  double l2d = 0;
  double l3d = 0;
  double plane = 0;
};

class Trainer {
 public:
  // Copies what it needs from `input` (frames and masks must stay valid only during construction).
  Trainer(const OptimizerOptions& options, const sdk::OptimizationInput& input);

  // One iteration (iteration() counts from 0 before the first).
  void Step();
  int iteration() const { return iteration_; }
  const IterationLosses& losses() const { return losses_; }
  std::int64_t gaussian_count() const { return state_.size(); }
  double extent() const { return extent_; }
  const GaussianState& state() const { return state_; }
  GaussianState& mutable_state() { return state_; }
  const Classifier& classifier() const { return classifier_; }
  const std::vector<sdk::label_t>& classes() const { return classes_; }
  int active_sh_degree() const;
  const DensifyResult& densify_totals() const { return densify_totals_; }
  // Bytes held by the state, the render buffers and the training images.
  std::size_t bytes() const;

  // The field as it stands: labels = classifier argmax of each identity, classifier attached.
  sdk::GaussianField Field() const;
  // Refits every Gaussian's plane (done on the schedule; exposed for tests).
  void RefitPlanes();

 private:
  struct View {
    render::RenderCamera camera;
    std::vector<float> rgb;             // [H, W, 3] in [0, 1]
    std::vector<std::int32_t> classes;  // [H, W] class index, -1 = ignore; empty without masks
  };

  void Render(const View& view);
  void AdamUpdates();
  void Schedules();

  OptimizerOptions options_;
  core::Device device_;
  std::vector<View> views_;
  std::vector<sdk::label_t> classes_;
  int background_class_ = -1;
  double extent_ = 1;
  std::int64_t initial_count_ = 0;
  GaussianState state_;
  Classifier classifier_;
  AdamMoments m_classifier_w_, m_classifier_b_;
  std::mt19937_64 rng_;
  std::vector<int> order_;
  int iteration_ = 0;
  IterationLosses losses_;
  DensifyResult densify_totals_;

  // Buffers reused across iterations.
  render::ForwardState forward_;
  std::vector<float> color_, features_, v_color_, v_features_image_;
  std::vector<float> v_means_, v_log_scales_, v_rotations_, v_opacity_, v_sh_, v_identity_, v_means2d_;
  std::vector<float> v_classifier_w_, v_classifier_b_;
  std::vector<std::int32_t> sample_targets_;
  std::vector<float> sample_features_, sample_grads_;
  std::vector<std::int64_t> sample_ids_;
};

// The optimiser stage: resolves the device, runs options.iterations steps with progress (a false
// return from `progress` stops early), fills the field and summary.
void RunOptimization(const OptimizerOptions& options, const sdk::OptimizationInput& input,
                     const sdk::ProgressCallback& progress, sdk::GaussianField* field, sdk::StageSummary* summary);

}  // namespace ccgs::optim
