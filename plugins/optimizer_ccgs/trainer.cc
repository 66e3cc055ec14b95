#include "plugins/optimizer_ccgs/trainer.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <chrono>
#include <future>
#include <sstream>
#include <string_view>

#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/core/parallel_for.h"
#include "framework/core/timer.h"
#include "framework/render/stage_clock.h"
#include "plugins/optimizer_ccgs/initialize.h"
#include "plugins/optimizer_ccgs/losses_impl.h"
#include "plugins/optimizer_ccgs/loss_terms.h"
#include "plugins/optimizer_ccgs/training_ops.h"

namespace ccgs::optim {

namespace {

double ExponentialRate(double init, double final_rate, int step, int max_steps) {
  const double t = std::clamp(static_cast<double>(step) / std::max(1, max_steps), 0.0, 1.0);
  return std::exp(std::log(init) * (1 - t) + std::log(final_rate) * t);
}

template <typename T>
void Upload(render::DeviceArray<T>* array, core::Device device, const std::vector<T>& host) {
  array->SetDevice(device);
  array->CopyFromHost(host);
}

// The classes the classifier scores: `base` (P^s's labels, kNoObject among them the background
// class, or a start field's classes) and every mask id, kNoObject from the masks only when
// unlabelled pixels train a background class.
std::vector<sdk::label_t> TrainingClasses(std::vector<sdk::label_t> base, std::span<const sdk::MaskSet> masks,
                                          bool ignore_unlabelled) {
  std::vector<sdk::label_t> mask_ids = CollectClasses(masks, sdk::SegmentedPointCloud{});
  if (ignore_unlabelled) mask_ids.erase(std::remove(mask_ids.begin(), mask_ids.end(), sdk::kNoObject), mask_ids.end());
  base.insert(base.end(), mask_ids.begin(), mask_ids.end());
  std::sort(base.begin(), base.end());
  base.erase(std::unique(base.begin(), base.end()), base.end());
  return base;
}

}  // namespace

// A plane refit running on a CPU thread while the device trains (CUDA back end).
struct Trainer::PendingRefit {
  std::future<LocalPlanes> planes;
  std::int64_t count = 0;  // Gaussians when the snapshot was taken
};

Trainer::Trainer(const OptimizerOptions& options, const sdk::OptimizationInput& input)
    : Trainer(options, input, nullptr) {}

Trainer::Trainer(const OptimizerOptions& options, const sdk::OptimizationInput& input, const sdk::GaussianField& start)
    : Trainer(options, input, &start) {}

Trainer::Trainer(const OptimizerOptions& options, const sdk::OptimizationInput& input, const sdk::GaussianField* start)
    : options_(options), rng_(options.seed) {
  options_.Check();
  device_ = core::ResolveDevice(options_.device);
  mirror_ = DeviceMirror(device_);
  CCGS_CHECK_INPUT(start || input.cloud != nullptr, "optimiser: no segmented point cloud given");
  CCGS_CHECK_INPUT(!input.frames.empty(), "optimiser: no training frames given");
  CCGS_CHECK_INPUT(input.masks.empty() || input.masks.size() == input.frames.size(),
                   "optimiser: " << input.masks.size() << " mask sets for " << input.frames.size()
                                 << " frames (one per training view, or none)");
  // Without P^s (a 2D-only association) the frames' depth stands in for it.
  sdk::SegmentedPointCloud fallback;
  const sdk::SegmentedPointCloud* cloud = input.cloud;
  if (!start && cloud->size() == 0) {
    fallback = CloudFromFrames(input.frames, input.masks, options_.max_initial_gaussians);
    cloud = &fallback;
    CCGS_WARN("optimiser: no segmented point cloud given; initialised from " << fallback.size()
                                                                             << " depth points labelled by the masks");
  }
  const std::vector<sdk::label_t> base =
      start ? start->class_labels : std::vector<sdk::label_t>(cloud->labels.begin(), cloud->labels.end());
  classes_ = TrainingClasses(base, input.masks, options_.l2d_ignore_unlabelled);
  background_class_ = ClassIndex(classes_, sdk::kNoObject);
  views_.resize(input.frames.size());
  std::vector<std::int32_t> classes;
  for (std::size_t i = 0; i < input.frames.size(); ++i) {
    const sdk::Frame& frame = input.frames[i];
    View& view = views_[i];
    CCGS_CHECK_INPUT(frame.rgb.channels == 3 && frame.rgb.width == frame.camera.width &&
                         frame.rgb.height == frame.camera.height,
                     "optimiser: frame '" << frame.name << "' has a " << frame.rgb.width << "x" << frame.rgb.height
                                          << "x" << frame.rgb.channels << " image for a " << frame.camera.width
                                          << "x" << frame.camera.height << " camera");
    view.camera = render::RenderCamera::FromSdk(frame.camera);
    if (options_.train_geometry) Upload(&view.rgb, device_, frame.rgb.pixels);  // only the image loss reads it
    if (!input.masks.empty()) {
      const sdk::LabelImage& labels = input.masks[i].labels;
      CCGS_CHECK_INPUT(labels.width == frame.rgb.width && labels.height == frame.rgb.height && labels.channels == 1,
                       "optimiser: masks of frame '" << frame.name << "' are " << labels.width << "x" << labels.height
                                                     << "x" << labels.channels << ", the image is "
                                                     << frame.rgb.width << "x" << frame.rgb.height);
      classes.resize(labels.pixels.size());
      view.labelled_pixels = 0;
      for (std::size_t p = 0; p < labels.pixels.size(); ++p) {
        const sdk::label_t l = labels.pixels[p];
        classes[p] = (l == sdk::kNoObject && options_.l2d_ignore_unlabelled) ? -1 : ClassIndex(classes_, l);
        view.labelled_pixels += classes[p] >= 0 ? 1 : 0;
      }
      Upload(&view.classes, device_, classes);
    }
  }
  if (start) {
    StartFrom(*start);
  } else {
    InitialField init = InitializeField(*cloud, classes_, options_.sh_degree, options_.identity_dim,
                                        options_.max_initial_gaussians, options_.seed);
    host_.field = std::move(init.field);
    host_.ResetAuxiliary();
    host_.targets = std::move(init.targets);
    classifier_ = std::move(init.classifier);
  }
  m_classifier_w_.m.assign(classifier_.weights.size(), 0.f);
  m_classifier_w_.v.assign(classifier_.weights.size(), 0.f);
  m_classifier_b_.m.assign(classifier_.bias.size(), 0.f);
  m_classifier_b_.v.assign(classifier_.bias.size(), 0.f);
  extent_ = SceneExtent(input.frames, host_.field.means);
  initial_count_ = host_.size();
  for (auto* a : {&color_, &features_, &depth_, &alpha_, &v_color_, &v_features_image_, &v_depth_, &v_alpha_,
                  &v_means_, &v_log_scales_, &v_rotations_, &v_opacity_, &v_sh_, &v_identity_, &v_means2d_,
                  &v_classifier_w_, &v_classifier_b_})
    a->SetDevice(device_);
  candidates_.SetDevice(device_);
  identity_workspace_ = IdentityLossWorkspace(device_);
  terms_ = BuildLossTerms(options_, input, device_);
  int sums = 0;
  for (const auto& term : terms_) {
    sum_offsets_.push_back(sums);
    sums += term->sum_count();
    const RenderChannels c = term->channels();
    channels_.color |= c.color;
    channels_.features |= c.features;
    channels_.depth |= c.depth;
  }
  normalisers_.assign(terms_.size(), 0.0);
  sums_.SetDevice(device_);
  sums_.Resize(sums);
  sums_.SetZero();
  if (options_.train_geometry && (options_.plane_regularization || options_.split_projection)) RefitPlanes();
  StateChangedOnHost();
}

void Trainer::StartFrom(const sdk::GaussianField& start) {
  const std::int64_t n = static_cast<std::int64_t>(start.size());
  const int d = options_.identity_dim;
  const std::size_t k_start = start.class_labels.size();
  CCGS_CHECK_INPUT(n > 0, "optimiser: the start field has no Gaussians");
  CCGS_CHECK_INPUT(start.identity_dim == d && start.identity.size() == static_cast<std::size_t>(n) * d,
                   "optimiser: the start field has identity_dim " << start.identity_dim << " (" << start.identity.size()
                                                                   << " values for " << n
                                                                   << " Gaussians); option 'identity_dim' is " << d);
  CCGS_CHECK_INPUT(k_start > 0 && start.classifier_weights.size() == k_start * d &&
                       start.classifier_bias.size() == k_start && start.labels.size() == static_cast<std::size_t>(n),
                   "optimiser: the start field has no classifier for its "
                       << k_start << " classes (" << start.classifier_weights.size() << " weights, "
                       << start.classifier_bias.size() << " biases, " << start.labels.size() << " labels)");
  host_.field = start;
  host_.ResetAuxiliary();
  if (!options_.train_geometry) {
    // Nothing reads the moments of the frozen groups or the densification statistics.
    for (AdamMoments* m : {&host_.m_means, &host_.m_log_scales, &host_.m_rotations, &host_.m_opacity, &host_.m_sh})
      m->m = {}, m->v = {};
    host_.grad_accum = {}, host_.grad_count = {}, host_.max_radii = {};
  }
  const int classes_n = static_cast<int>(classes_.size());
  classifier_.dim = d;
  classifier_.classes = classes_n;
  classifier_.weights.assign(static_cast<std::size_t>(classes_n) * d, 0.f);
  classifier_.bias.assign(classes_n, 0.f);
  for (std::size_t k = 0; k < k_start; ++k) {
    const int row = ClassIndex(classes_, start.class_labels[k]);
    std::copy_n(start.classifier_weights.begin() + k * d, d,
                classifier_.weights.begin() + static_cast<std::size_t>(row) * d);
    classifier_.bias[row] = start.classifier_bias[k];
  }
  for (std::int64_t i = 0; i < n; ++i)
    host_.targets[i] = start.labels[i] == sdk::kNoObject ? -1 : ClassIndex(classes_, start.labels[i]);
}

Trainer::~Trainer() {
  if (pending_refit_ && pending_refit_->planes.valid()) pending_refit_->planes.wait();
}

void Trainer::SkipTo(int iteration) {
  CCGS_CHECK(iteration >= iteration_, "Trainer::SkipTo(" << iteration << "): already at iteration " << iteration_);
  iteration_ = iteration;
}

int Trainer::active_sh_degree() const {
  return std::min(options_.sh_degree, iteration_ / options_.ShIncreaseInterval());
}

template <typename T>
T* Trainer::On(const std::vector<T>& host) const {
  return device_.is_cuda() ? mirror_.Of(host) : const_cast<T*>(host.data());
}

void Trainer::UploadState() {
  if (device_.is_cuda()) {
    VisitArrays(host_, [&](const char*, auto& array, int, bool) { mirror_.Upload(array); });
    for (const std::vector<float>* a : {&classifier_.weights, &classifier_.bias, &m_classifier_w_.m,
                                        &m_classifier_w_.v, &m_classifier_b_.m, &m_classifier_b_.v})
      mirror_.Upload(*a);
  }
  device_current_ = true;
}

void Trainer::DownloadState() const {
  if (host_current_) return;
  VisitArrays(host_, [&](const char*, auto& array, int, bool) { mirror_.Download(&array); });
  for (std::vector<float>* a : {&classifier_.weights, &classifier_.bias, &m_classifier_w_.m, &m_classifier_w_.v,
                                &m_classifier_b_.m, &m_classifier_b_.v})
    mirror_.Download(a);
  host_current_ = true;
}

void Trainer::StateChangedOnHost() {
  std::vector<std::int32_t> candidates;
  candidates.reserve(host_.targets.size());
  for (std::size_t i = 0; i < host_.targets.size(); ++i) {
    if (host_.targets[i] >= 0) candidates.push_back(static_cast<std::int32_t>(i));
  }
  candidates_.CopyFromHost(candidates);
  plane_count_ = host_.planes.valid_count();
  device_current_ = false;
}

const GaussianState& Trainer::state() const {
  DownloadState();
  return host_;
}

GaussianState& Trainer::mutable_state() {
  FinishPlaneRefit(true);
  DownloadState();
  StateChangedOnHost();
  return host_;
}

const Classifier& Trainer::classifier() const {
  DownloadState();
  return classifier_;
}

void Trainer::set_profile(core::StageTimes* times) { profile_ = times; }

void Trainer::SetPlanes(LocalPlanes planes) {
  host_.planes = std::move(planes);
  plane_count_ = host_.planes.valid_count();
  if (device_.is_cuda() && device_current_) {
    mirror_.Upload(host_.planes.points);
    mirror_.Upload(host_.planes.normals);
    mirror_.Upload(host_.planes.valid);
  }
}

void Trainer::RefitPlanes() {
  FinishPlaneRefit(true);
  DownloadState();
  SetPlanes(FitLocalPlanes(host_.field.means.data(), host_.size(), host_.targets.data(), options_.plane_knn,
                           background_class_));
}

void Trainer::StartPlaneRefit() {
  if (!device_.is_cuda()) {
    // The CPU trains on the same cores: nothing to overlap with.
    RefitPlanes();
    return;
  }
  if (pending_refit_) return;  // the previous refit is still running
  // A snapshot of the centres; the classes change only on the host.
  std::vector<float> means;
  mirror_.CopyToHost(host_.field.means, &means);
  auto pending = std::make_unique<PendingRefit>();
  pending->count = host_.size();
  pending->planes = std::async(std::launch::async, [means = std::move(means), targets = host_.targets,
                                                    k = options_.plane_knn, skip = background_class_] {
    return FitLocalPlanes(means.data(), static_cast<std::int64_t>(targets.size()), targets.data(), k, skip);
  });
  pending_refit_ = std::move(pending);
}

void Trainer::FinishPlaneRefit(bool wait) {
  if (!pending_refit_) return;
  std::future<LocalPlanes>& f = pending_refit_->planes;
  if (!wait && f.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
  LocalPlanes planes = f.get();
  const bool current = pending_refit_->count == host_.size();
  pending_refit_.reset();
  // Rows only move in densification, which waits for the refit first: the count always matches.
  CCGS_CHECK(current, "optimiser: a plane refit finished for " << planes.size() << " Gaussians, the state has "
                                                                << host_.size());
  SetPlanes(std::move(planes));
}

std::size_t Trainer::bytes() const {
  std::size_t total = forward_.bytes() + mirror_.bytes();
  auto add = [&](const auto& v) { total += v.size() * sizeof(v[0]); };
  VisitArrays(host_, [&](const char*, const auto& array, int, bool) { add(array); });
  for (const auto* a : {&color_, &features_, &depth_, &alpha_, &v_color_, &v_features_image_, &v_depth_, &v_alpha_,
                        &v_means_, &v_log_scales_, &v_rotations_, &v_opacity_, &v_sh_, &v_identity_, &v_means2d_})
    total += a->bytes();
  for (const auto& term : terms_) total += term->bytes();
  total += identity_workspace_.logit_grads.bytes();
  for (const View& v : views_) total += v.rgb.bytes() + v.classes.bytes();
  return total;
}

render::GaussianParams Trainer::Params() const {
  const sdk::GaussianField& f = host_.field;
  render::GaussianParams g;
  g.count = host_.size();
  g.means = On(f.means);
  g.log_scales = On(f.log_scales);
  g.quats = On(f.rotations);
  g.opacity_logits = On(f.opacity_logits);
  g.sh = On(f.sh);
  g.sh_coefficients = f.sh_coefficients();
  // Without a term reading colour, degree 0 is the cheapest projection (the colour is not blended).
  g.sh_degree = channels_.color ? std::min(active_sh_degree(), f.sh_degree) : 0;
  g.features = On(f.identity);
  g.feature_dim = f.identity_dim;
  return g;
}

ClassifierBuffers Trainer::ClassifierOnDevice() {
  return {classifier_.dim, classifier_.classes, On(classifier_.weights), On(classifier_.bias),
          v_classifier_w_.data(), v_classifier_b_.data()};
}

double IterationLosses::Of(std::string_view name) const {
  for (const TermLoss& t : terms) {
    if (t.name == name) return t.value;
  }
  return 0;
}

const IterationLosses& Trainer::losses() const {
  if (losses_current_) return losses_;
  const std::vector<double> sums = sums_.ToHost();
  losses_ = {};
  std::vector<TermLoss> parts;
  for (std::size_t t = 0; t < terms_.size(); ++t) {
    const LossTerm& term = *terms_[t];
    const double* own = sums.data() + sum_offsets_[t];
    const double normaliser = normalisers_[t];
    const double value = normaliser > 0 ? term.Value(own, normaliser) : 0.0;
    losses_.terms.push_back({term.name(), term.weight(), value});
    losses_.total += term.weight() * value;
    if (normaliser > 0)
      for (const auto& [name, part] : term.Parts(own, normaliser)) parts.push_back({name, 0.0, part});
  }
  losses_.terms.insert(losses_.terms.end(), parts.begin(), parts.end());
  losses_.image = losses_.Of("image");
  losses_.l1 = losses_.Of("l1");
  losses_.ssim = options_.lambda_dssim > 0 ? losses_.Of("ssim") : 1.0;
  losses_.l2d = losses_.Of("l2d");
  losses_.l3d = losses_.Of("l3d");
  losses_.plane = losses_.Of("plane");
  losses_current_ = true;
  return losses_;
}

void Trainer::Step() {
  if (!device_current_) UploadState();
  FinishPlaneRefit(false);
  if (order_.empty() || iteration_ % static_cast<int>(views_.size()) == 0) {
    order_.resize(views_.size());
    std::iota(order_.begin(), order_.end(), 0);
    std::shuffle(order_.begin(), order_.end(), rng_);
  }
  const View& view = views_[order_[iteration_ % views_.size()]];
  const int w = view.camera.width, h = view.camera.height, d = options_.identity_dim;
  const std::int64_t n = host_.size();
  const std::size_t pixels = static_cast<std::size_t>(w) * h;
  sdk::GaussianField& f = host_.field;
  const render::GaussianParams params = Params();

  // Render identity features and, when a term reads them, colour and depth.
  if (channels_.color) color_.Resize(pixels * 3);
  features_.Resize(pixels * d);
  render::RenderOptions ropts;
  const float grey = static_cast<float>(options_.background);
  ropts.background = {grey, grey, grey};
  render::RenderOutputs outputs;
  outputs.color = channels_.color ? color_.data() : nullptr;
  outputs.features = features_.data();
  if (channels_.depth) {
    depth_.Resize(pixels);
    alpha_.Resize(pixels);
    outputs.depth = depth_.data();
    outputs.alpha = alpha_.data();
  }
  forward_.profile = profile_;
  render::Forward(device_, view.camera, params, ropts, outputs, &forward_);  // times its stages
  render::StageClock clock(profile_, device_);

  // What the terms see of this step.
  sums_.SetZero();
  v_classifier_w_.Resize(classifier_.weights.size());
  v_classifier_b_.Resize(classifier_.bias.size());
  v_classifier_w_.SetZero();
  v_classifier_b_.SetZero();
  if (channels_.color) v_color_.Resize(pixels * 3);
  if (channels_.features) v_features_image_.Resize(pixels * d);
  if (channels_.depth) {
    v_depth_.Resize(pixels);
    v_alpha_.Resize(pixels);
  }
  LossStep step;
  step.device = device_;
  step.view = order_[iteration_ % views_.size()];
  step.iteration = iteration_;
  step.seed = options_.seed;
  step.width = w;
  step.height = h;
  step.feature_dim = d;
  step.color = channels_.color ? color_.data() : nullptr;
  step.features = features_.data();
  step.depth = channels_.depth ? depth_.data() : nullptr;
  step.alpha = channels_.depth ? alpha_.data() : nullptr;
  step.target_rgb = view.rgb.empty() ? nullptr : view.rgb.data();
  step.classes = view.classes.empty() ? nullptr : view.classes.data();
  step.labelled_pixels = view.labelled_pixels;
  step.v_color = channels_.color ? v_color_.data() : nullptr;
  step.v_features = channels_.features ? v_features_image_.data() : nullptr;
  step.v_depth = channels_.depth ? v_depth_.data() : nullptr;
  step.v_alpha = channels_.depth ? v_alpha_.data() : nullptr;
  step.count = n;
  step.means = On(f.means);
  step.identity = On(f.identity);
  step.targets = On(host_.targets);
  step.candidates = candidates_.data();
  step.candidate_count = static_cast<std::int64_t>(candidates_.size());
  step.plane_points = On(host_.planes.points);
  step.plane_normals = On(host_.planes.normals);
  step.plane_valid = On(host_.planes.valid);
  step.plane_count = plane_count_;
  const bool geometry = options_.train_geometry;
  step.v_means = geometry ? v_means_.data() : nullptr;
  step.v_identity = v_identity_.data();
  step.classifier = ClassifierOnDevice();
  step.identity_workspace = &identity_workspace_;
  // Each term with something to add this step, weighted here; a skipped image-space term's
  // channels get zero gradients.
  auto run_terms = [&](GradientSpace space) {
    for (std::size_t t = 0; t < terms_.size(); ++t) {
      LossTerm& term = *terms_[t];
      if (term.space() != space) continue;
      normalisers_[t] = term.Normaliser(step);
      if (normalisers_[t] > 0) {
        term.Accumulate(step, static_cast<float>(term.weight() / normalisers_[t]), sums_.data() + sum_offsets_[t]);
      } else if (space == GradientSpace::kImage) {
        const RenderChannels c = term.channels();
        if (c.color) v_color_.SetZero();
        if (c.features) v_features_image_.SetZero();
        if (c.depth) {
          v_depth_.SetZero();
          v_alpha_.SetZero();
        }
      }
      clock.Lap(term.stage());
    }
  };
  run_terms(GradientSpace::kImage);

  // Backward through the rasteriser: the identity gradients, and those of geometry and colour
  // where they train.
  v_identity_.Resize(n * d);
  render::OutputGradients og;
  og.v_color = step.v_color;
  og.v_features = step.v_features;
  og.v_depth = step.v_depth;
  og.v_alpha = step.v_alpha;
  render::GaussianGradients gg;
  gg.v_features = v_identity_.data();
  if (geometry) {
    v_means_.Resize(n * 3);
    v_log_scales_.Resize(n * 3);
    v_rotations_.Resize(n * 4);
    v_opacity_.Resize(n);
    v_sh_.Resize(f.sh.size());
    v_means2d_.Resize(n * 2);
    gg.v_means = v_means_.data();
    gg.v_log_scales = v_log_scales_.data();
    gg.v_quats = v_rotations_.data();
    gg.v_opacity_logits = v_opacity_.data();
    gg.v_sh = v_sh_.data();
    gg.v_means2d = v_means2d_.data();
  }
  render::Backward(params, forward_, og, gg);  // times itself ("backward")
  clock.Restart();

  // The Gaussian-space terms add to the gradients the backward wrote.
  step.v_means = gg.v_means;
  step.v_identity = v_identity_.data();
  run_terms(GradientSpace::kGaussian);

  // Densification statistics (before the parameters move), then Adam.
  if (geometry)
    AccumulateScreenGradients(device_, forward_.radii.data(), v_means2d_.data(), n, w, h, On(host_.grad_accum),
                              On(host_.grad_count), On(host_.max_radii));
  AdamUpdates();
  clock.Lap("optimizer");
  losses_current_ = false;
  host_current_ = !device_.is_cuda();
  ++iteration_;
  Schedules();
}

void Trainer::AdamUpdates() {
  const std::int64_t step = iteration_ + 1;
  auto at = [&](double lr) { return render::MakeAdamStep<float>(static_cast<float>(lr), step); };
  const double lr_pos = extent_ * ExponentialRate(options_.lr_position_init, options_.lr_position_final, iteration_,
                                                  options_.iterations);
  sdk::GaussianField& f = host_.field;
  auto group = [&](std::vector<float>& param, AdamMoments& moments, const render::DeviceArray<float>& grad,
                   double lr) {
    AdamGroup g;
    g.param = On(param);
    g.m = On(moments.m);
    g.v = On(moments.v);
    g.grad = grad.data();
    g.count = static_cast<std::int64_t>(param.size());
    g.primary = g.secondary = at(lr);
    return g;
  };
  // SH: the DC coefficient and the rest have different rates; coefficients above the active degree
  // have zero gradients and zero moments, so Adam would leave them as they are: skip them.
  AdamGroup sh = group(f.sh, host_.m_sh, v_sh_, options_.lr_sh_dc);
  sh.row_stride = f.sh_coefficients() * 3;
  sh.row_active = sdk::ShCoefficientCount(active_sh_degree()) * 3;
  sh.row_primary = 3;
  sh.secondary = at(options_.lr_sh_rest);
  const AdamGroup groups[] = {group(f.identity, host_.m_identity, v_identity_, options_.lr_identity),
                              group(classifier_.weights, m_classifier_w_, v_classifier_w_, options_.lr_classifier),
                              group(classifier_.bias, m_classifier_b_, v_classifier_b_, options_.lr_classifier),
                              group(f.means, host_.m_means, v_means_, lr_pos),
                              group(f.log_scales, host_.m_log_scales, v_log_scales_, options_.lr_scaling),
                              group(f.rotations, host_.m_rotations, v_rotations_, options_.lr_rotation),
                              group(f.opacity_logits, host_.m_opacity, v_opacity_, options_.lr_opacity),
                              sh};
  // Frozen geometry and colour: only the first three (identity and classifier) step.
  AdamGroups(device_, groups, options_.train_geometry ? static_cast<int>(std::size(groups)) : 3);
}

void Trainer::Schedules() {
  if (!options_.train_geometry) return;  // every schedule moves geometry or colour
  const int it = iteration_;  // iterations done, as 3DGS counts
  const int from = options_.DensifyFrom(), until = options_.DensifyUntil();
  const int interval = options_.DensificationInterval();
  const int reset = options_.OpacityResetInterval();
  render::StageClock clock(profile_, device_);
  if (it < until) {
    if (it > from && it % interval == 0) {
      // Rows are about to move: the refit in flight must land first.
      FinishPlaneRefit(true);
      clock.Lap("plane_refit_wait");
      DensifyOptions dopts;
      dopts.grad_threshold = options_.densify_grad_threshold;
      dopts.percent_dense = options_.percent_dense;
      dopts.extent = extent_;
      dopts.split_projection = options_.split_projection;
      dopts.min_opacity = options_.min_opacity;
      dopts.prune_large = it > reset;
      dopts.max_screen_radius = options_.max_screen_radius;
      dopts.max_world_scale = options_.max_world_scale;
      dopts.max_gaussians = std::min<std::int64_t>(
          options_.max_gaussians, static_cast<std::int64_t>(options_.max_growth * static_cast<double>(initial_count_)));
      // The CPU state is the host's own: Densify works on it directly.
      const DensifyResult r = device_.is_cuda() ? DensifyOnDevice(dopts) : Densify(&host_, dopts, &rng_);
      densify_totals_.cloned += r.cloned;
      densify_totals_.split += r.split;
      densify_totals_.pruned += r.pruned;
      if (!device_.is_cuda()) StateChangedOnHost();
      clock.Lap("densify");
    }
    if (options_.OpacityResetAt(it)) {
      DownloadState();
      ResetOpacity(&host_);
      StateChangedOnHost();
      clock.Lap("densify");
    }
  }
  if ((options_.plane_regularization || options_.split_projection) &&
      it % options_.PlaneRefitInterval() == 0) {
    if (!device_current_) UploadState();  // the refit reads the device's centres
    StartPlaneRefit();
    clock.Lap("plane_refit");
  }
}

DensifyResult Trainer::DensifyOnDevice(const DensifyOptions& options) {
  if (!device_current_) UploadState();
  // The plan reads the statistics, scales, rotations, opacities and centres (the classes and
  // planes are current on the host): only those come back.
  for (std::vector<float>* a : {&host_.grad_accum, &host_.grad_count, &host_.max_radii, &host_.field.log_scales,
                                &host_.field.rotations, &host_.field.opacity_logits, &host_.field.means})
    mirror_.Download(a);
  const DensifyPlan plan = PlanDensify(host_, options, &rng_);
  const std::int64_t rows = static_cast<std::int64_t>(plan.sources.size());
  render::DeviceArray<std::int64_t> sources(device_), child_rows(device_);
  render::DeviceArray<std::uint8_t> added(device_);
  render::DeviceArray<float> child_means(device_), child_log_scales(device_);
  sources.CopyFromHost(plan.sources);
  added.CopyFromHost(plan.added);
  // Every array moves on the device; on the host only the classes, planes and labels (which the
  // host keeps current), the rest is resized and stays stale until the next download.
  VisitArrays(host_, [&](const char*, auto& array, int stride, bool zeroed) {
    mirror_.GatherRowsOf(array, stride, zeroed, sources.data(), added.data(), rows);
  });
  const auto host_kept = [](const char* name) {
    const std::string_view n(name);
    return n == "targets" || n == "labels" || n.rfind("plane ", 0) == 0;
  };
  ApplyDensifyPlan(plan, &host_, host_kept);
  child_rows.CopyFromHost(plan.child_rows);
  child_means.CopyFromHost(plan.child_means);
  child_log_scales.CopyFromHost(plan.child_log_scales);
  const std::int64_t children = static_cast<std::int64_t>(plan.child_rows.size());
  SetRows(device_, child_rows.data(), children, child_means.data(), 3, mirror_.Of(host_.field.means));
  SetRows(device_, child_rows.data(), children, child_log_scales.data(), 3, mirror_.Of(host_.field.log_scales));
  for (const std::vector<float>* a : {&host_.grad_accum, &host_.grad_count, &host_.max_radii})
    render::ZeroDeviceBytes(device_, mirror_.Of(*a), a->size() * sizeof(float));
  host_current_ = false;
  // Candidates and the plane count from the host's classes and planes; the device copy is current.
  StateChangedOnHost();
  device_current_ = true;
  return plan.result;
}

sdk::GaussianField Trainer::Field() const {
  DownloadState();
  sdk::GaussianField field = host_.field;
  const int d = classifier_.dim, k = classifier_.classes;
  field.classifier_weights = classifier_.weights;
  field.classifier_bias = classifier_.bias;
  field.class_labels = classes_;
  const std::int64_t n = host_.size();
  core::ParallelForRange(n, 4096, [&](std::int64_t begin, std::int64_t end) {
    std::vector<float> logits(k);
    for (std::int64_t i = begin; i < end; ++i) {
      ClassifierLogits(classifier_.weights.data(), classifier_.bias.data(), field.identity.data() + i * d, d, k,
                       logits.data());
      field.labels[i] = classes_[std::max_element(logits.begin(), logits.end()) - logits.begin()];
    }
  });
  return field;
}

bool StepWithProgress(Trainer& trainer, int iterations, int progress_interval, const std::string& step_name,
                      const sdk::ProgressCallback& progress, const std::function<void(const Trainer&)>& after_step) {
  while (trainer.iteration() < iterations) {
    trainer.Step();
    if (after_step) after_step(trainer);
    const bool report = trainer.iteration() % progress_interval == 0 || trainer.iteration() == iterations;
    if (!report) continue;
    sdk::ProgressEvent event;
    event.step = step_name;
    event.done = trainer.iteration();
    event.total = iterations;
    const IterationLosses& l = trainer.losses();
    event.figures = {{"loss", l.total}};
    for (const TermLoss& term : l.terms) event.figures.emplace_back(term.name, term.value);
    event.figures.emplace_back("gaussians", static_cast<double>(trainer.gaussian_count()));
    if (!sdk::ReportProgress(progress, event)) return false;
  }
  return true;
}

void RunOptimization(const OptimizerOptions& options, const sdk::OptimizationInput& input,
                     const sdk::ProgressCallback& progress, sdk::GaussianField* field, sdk::StageSummary* summary,
                     core::StageTimes* profile) {
  core::Timer timer;
  Trainer trainer(options, input);
  trainer.set_profile(profile);
  const double setup_seconds = timer.Seconds();
  const bool stopped = !StepWithProgress(trainer, options.iterations, options.progress_interval, "optimise", progress);
  *field = trainer.Field();
  const double seconds = timer.Seconds();
  const IterationLosses& l = trainer.losses();
  summary->stopped_early = stopped;
  summary->figures = {{"iterations", static_cast<double>(trainer.iteration())},
                      {"seconds", seconds},
                      {"setup_seconds", setup_seconds},
                      {"seconds_per_iteration", trainer.iteration() > 0 ? (seconds - setup_seconds) / trainer.iteration() : 0},
                      {"loss_total", l.total},
                      {"ssim_train", l.ssim},
                      {"gaussians", static_cast<double>(trainer.gaussian_count())},
                      {"classes", static_cast<double>(trainer.classes().size())},
                      {"cloned", static_cast<double>(trainer.densify_totals().cloned)},
                      {"split", static_cast<double>(trainer.densify_totals().split)},
                      {"pruned", static_cast<double>(trainer.densify_totals().pruned)},
                      {"state_bytes", static_cast<double>(trainer.bytes())},
                      {"peak_memory_bytes", static_cast<double>(core::PeakMemoryBytes())}};
  // Every term's value (and the image loss's l1), by name.
  for (const TermLoss& term : l.terms) {
    if (term.name != "ssim") summary->figures.emplace_back("loss_" + term.name, term.value);
  }
  std::ostringstream brief;
  brief << trainer.iteration() << " iterations on " << trainer.device().ToString() << " in " << seconds << " s, " << trainer.gaussian_count()
        << " Gaussians, loss " << l.total << (stopped ? " (stopped early)" : "");
  summary->brief = brief.str();
}

}  // namespace ccgs::optim
