// The CCGS optimisation loop, one iteration at a time: render a training view, the image-space loss
// terms (loss_terms.h: L_img, L_2d, ...) on the rendered outputs, backward through the rasteriser,
// the Gaussian-space terms (L_3d, L_plane) on the Gaussians themselves, Adam on every parameter
// group, and the schedules (SH degree, plane refits, densification, opacity resets); or, with
// OptimizerOptions::train_geometry false, L_2d and L_3d on the identities and classifier alone.
// One loop for both back ends: every
// per-iteration operation is a device-dispatched op (render::Forward/Backward, render::ImageLoss,
// training_ops.h) over buffers in the memory of the trainer's device. On the CPU the state lives
// in host arrays; on CUDA it lives on the device (DeviceMirror) and comes back to the host only
// for densification, the plane refit (run on a CPU thread, overlapped with training) and the
// final field. RunOptimization picks the back end from options.device.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "ccgs/sdk/gaussian_optimizer.h"
#include "framework/core/device.h"
#include "framework/core/timer.h"
#include "framework/render/rasterizer.h"
#include "plugins/optimizer_ccgs/densify.h"
#include "plugins/optimizer_ccgs/device_mirror.h"
#include "plugins/optimizer_ccgs/gaussian_state.h"
#include "plugins/optimizer_ccgs/loss_terms.h"
#include "plugins/optimizer_ccgs/losses.h"
#include "plugins/optimizer_ccgs/optimizer_options.h"
#include "plugins/optimizer_ccgs/training_ops.h"

namespace ccgs::optim {

// One term's figures of an iteration.
struct TermLoss {
  std::string name;
  double weight = 0;
  double value = 0;  // the unweighted term (its sum over its normaliser; 0 when it was skipped)
};

struct IterationLosses {
  double total = 0;  // sum over the terms of weight * value
  // Every active term, in BuildLossTerms's order, then the named parts of a term's value (the
  // image loss's l1 and ssim, weight 0).
  std::vector<TermLoss> terms;
  // The value of the term or part `name` (0 when there is none).
  double Of(std::string_view name) const;
  // The paper's terms by name (0 when inactive).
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
  // Starts from the field `start` instead of P^s (input.cloud is not read): its Gaussians, identity
  // encodings ([N, options.identity_dim]) and classifier as they are, its labels the L_3d targets
  // (kNoObject: none). The classes are its class_labels and the mask ids; a mask id it has no class
  // for starts with a zero classifier row. With options.train_geometry false this is the
  // identity-only refinement of a field: Field() returns its geometry and colour bit for bit.
  // Throws ccgs::InputError when the field has no identity of that length or no classifier for it.
  Trainer(const OptimizerOptions& options, const sdk::OptimizationInput& input, const sdk::GaussianField& start);
  ~Trainer();

  // One iteration (iteration() counts from 0 before the first).
  void Step();
  int iteration() const { return iteration_; }
  // Continues the schedules from `iteration` as if that many had run (the SH degree, position rate
  // and densification window of that point; Adam's moments stay as they are), so a benchmark can
  // time a late step, at the full SH degree, without running the early ones.
  void SkipTo(int iteration);
  // The last iteration's losses (on CUDA this waits for the device).
  const IterationLosses& losses() const;
  std::int64_t gaussian_count() const { return host_.size(); }
  double extent() const { return extent_; }
  core::Device device() const { return device_; }
  // The state on the host (on CUDA brought back from the device first).
  const GaussianState& state() const;
  // For edits by tests: the host state, copied back to the device before the next step.
  GaussianState& mutable_state();
  const Classifier& classifier() const;
  const std::vector<sdk::label_t>& classes() const { return classes_; }
  int active_sh_degree() const;
  const DensifyResult& densify_totals() const { return densify_totals_; }
  // Gaussian-tile entries of the tile lists of the last rendered view.
  std::int64_t tile_entries() const { return forward_.intersection_count; }
  // Bytes held by the state, the render buffers and the training images (host and device).
  std::size_t bytes() const;
  // Adds each stage's time to `times` from now on (synchronising the device between stages);
  // null stops profiling.
  void set_profile(core::StageTimes* times);

  // The field as it stands: labels = classifier argmax of each identity, classifier attached.
  sdk::GaussianField Field() const;
  // Refits every Gaussian's plane now, synchronously (done on the schedule; exposed for tests).
  void RefitPlanes();

 private:
  struct View {
    render::RenderCamera camera;
    render::DeviceArray<std::uint8_t> rgb;       // [H, W, 3]
    render::DeviceArray<std::int32_t> classes;   // [H, W] class index, -1 = ignore; empty without masks
    std::int64_t labelled_pixels = 0;             // pixels with a class >= 0
  };
  struct PendingRefit;

  Trainer(const OptimizerOptions& options, const sdk::OptimizationInput& input, const sdk::GaussianField* start);
  // The state, classes' classifier and targets from `start` (the field constructor).
  void StartFrom(const sdk::GaussianField& start);

  // The device copy of a host array of the state (the array itself on the CPU).
  template <typename T>
  T* On(const std::vector<T>& host) const;
  render::GaussianParams Params() const;
  ClassifierBuffers ClassifierOnDevice();
  void UploadState();        // host -> device (CUDA), after the host state changed
  void DownloadState() const;  // device -> host (CUDA), before the host state is read
  void StateChangedOnHost();   // after a host edit: candidates, plane count, device copy
  void AdamUpdates();
  void Schedules();
  // Densification with the rows moved on the device (CUDA): the plan is made on the host from the
  // few arrays it reads.
  DensifyResult DensifyOnDevice(const DensifyOptions& options);
  void StartPlaneRefit();
  void FinishPlaneRefit(bool wait);
  void SetPlanes(LocalPlanes planes);

  OptimizerOptions options_;
  core::Device device_;
  std::vector<View> views_;
  std::vector<sdk::label_t> classes_;
  int background_class_ = -1;
  double extent_ = 1;
  std::int64_t initial_count_ = 0;
  // The state's home on the CPU, its host copy on CUDA (current when host_current_).
  mutable GaussianState host_;
  mutable Classifier classifier_;
  mutable AdamMoments m_classifier_w_, m_classifier_b_;
  mutable DeviceMirror mirror_;
  mutable bool host_current_ = true;
  bool device_current_ = false;
  std::int64_t plane_count_ = 0;  // Gaussians with a plane
  std::unique_ptr<PendingRefit> pending_refit_;
  std::mt19937_64 rng_;
  std::vector<int> order_;
  int iteration_ = 0;
  DensifyResult densify_totals_;
  core::StageTimes* profile_ = nullptr;

  // The loss terms, their sums on the device (term t at sum_offsets_[t]) and what divided them in
  // the last step (0: skipped).
  std::vector<std::unique_ptr<LossTerm>> terms_;
  std::vector<int> sum_offsets_;
  RenderChannels channels_;  // what the terms read, together
  render::DeviceArray<double> sums_;
  std::vector<double> normalisers_;
  mutable IterationLosses losses_;
  mutable bool losses_current_ = true;

  // Buffers on the device, reused across iterations.
  render::ForwardState forward_;
  IdentityLossWorkspace identity_workspace_;
  render::DeviceArray<float> color_, features_, depth_, alpha_, v_color_, v_features_image_, v_depth_, v_alpha_;
  render::DeviceArray<float> v_means_, v_log_scales_, v_rotations_, v_opacity_, v_sh_, v_identity_, v_means2d_;
  render::DeviceArray<float> v_classifier_w_, v_classifier_b_;
  render::DeviceArray<std::int32_t> candidates_;  // Gaussians with a class (L_3d draws among them)
};

// Steps `trainer` until it has done `iterations`, reporting progress under `step_name` every
// `progress_interval` iterations and at the last (figures: loss, each term, Gaussians);
// `after_step`, when given, sees the trainer after every step. Returns false when `progress` asked
// to stop (the loop stops there).
bool StepWithProgress(Trainer& trainer, int iterations, int progress_interval, const std::string& step_name,
                      const sdk::ProgressCallback& progress,
                      const std::function<void(const Trainer&)>& after_step = {});

// The optimiser stage: resolves the device, runs options.iterations steps with progress (a false
// return from `progress` stops early), fills the field and summary.
// With `profile`, every stage's time is added to it (see Trainer::set_profile).
void RunOptimization(const OptimizerOptions& options, const sdk::OptimizationInput& input,
                     const sdk::ProgressCallback& progress, sdk::GaussianField* field, sdk::StageSummary* summary,
                     core::StageTimes* profile = nullptr);

}  // namespace ccgs::optim
