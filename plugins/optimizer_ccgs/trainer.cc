#include "plugins/optimizer_ccgs/trainer.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/core/parallel_for.h"
#include "framework/core/timer.h"
#include "framework/render/adam_impl.h"
#include "framework/render/rasterize_impl.h"
#include "plugins/optimizer_ccgs/initialize.h"
#include "plugins/optimizer_ccgs/losses_impl.h"

namespace ccgs::optim {

namespace {

// Adam over a flat array, threaded.
void AdamArray(const render::AdamStep<float>& step, const std::vector<float>& grad, std::vector<float>* param,
               AdamMoments* moments) {
  const std::int64_t n = static_cast<std::int64_t>(param->size());
  float* p = param->data();
  float* m = moments->m.data();
  float* v = moments->v.data();
  const float* g = grad.data();
  core::ParallelForRange(n, 16384, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i) render::AdamUpdate(step, g[i], p + i, m + i, v + i);
  });
}

double ExponentialRate(double init, double final_rate, int step, int max_steps) {
  const double t = std::clamp(static_cast<double>(step) / std::max(1, max_steps), 0.0, 1.0);
  return std::exp(std::log(init) * (1 - t) + std::log(final_rate) * t);
}

}  // namespace

Trainer::Trainer(const OptimizerOptions& options, const sdk::OptimizationInput& input)
    : options_(options), rng_(options.seed) {
  options_.Check();
  // Only the CPU back end exists so far: "auto" settles on it, an explicit CUDA request is refused.
  device_ = options_.device == "auto" ? core::Device{} : core::ResolveDevice(options_.device);
  CCGS_CHECK_INPUT(!device_.is_cuda(), "optimiser: device '" << options_.device
                                           << "': the optimiser has no CUDA back end yet; use device=cpu or auto");
  CCGS_CHECK_INPUT(input.cloud != nullptr, "optimiser: no segmented point cloud given");
  CCGS_CHECK_INPUT(!input.frames.empty(), "optimiser: no training frames given");
  CCGS_CHECK_INPUT(input.masks.empty() || input.masks.size() == input.frames.size(),
                   "optimiser: " << input.masks.size() << " mask sets for " << input.frames.size()
                                 << " frames (one per training view, or none)");
  // Without P^s (a 2D-only association) the frames' depth stands in for it.
  sdk::SegmentedPointCloud fallback;
  const sdk::SegmentedPointCloud* cloud = input.cloud;
  if (cloud->size() == 0) {
    fallback = CloudFromFrames(input.frames, input.masks, options_.max_initial_gaussians);
    cloud = &fallback;
    CCGS_WARN("optimiser: no segmented point cloud given; initialised from " << fallback.size()
                                                                             << " depth points labelled by the masks");
  }
  classes_ = CollectClasses(options_.l2d_ignore_unlabelled ? std::span<const sdk::MaskSet>() : input.masks, *cloud);
  if (options_.l2d_ignore_unlabelled) {
    // Mask ids the cloud lacks still need a class.
    std::vector<sdk::label_t> extra = CollectClasses(input.masks, sdk::SegmentedPointCloud{});
    extra.erase(std::remove(extra.begin(), extra.end(), sdk::kNoObject), extra.end());
    classes_.insert(classes_.end(), extra.begin(), extra.end());
    std::sort(classes_.begin(), classes_.end());
    classes_.erase(std::unique(classes_.begin(), classes_.end()), classes_.end());
  }
  background_class_ = ClassIndex(classes_, sdk::kNoObject);
  views_.resize(input.frames.size());
  for (std::size_t i = 0; i < input.frames.size(); ++i) {
    const sdk::Frame& frame = input.frames[i];
    View& view = views_[i];
    CCGS_CHECK_INPUT(frame.rgb.channels == 3 && frame.rgb.width == frame.camera.width &&
                         frame.rgb.height == frame.camera.height,
                     "optimiser: frame '" << frame.name << "' has a " << frame.rgb.width << "x" << frame.rgb.height
                                          << "x" << frame.rgb.channels << " image for a " << frame.camera.width
                                          << "x" << frame.camera.height << " camera");
    view.camera = render::RenderCamera::FromSdk(frame.camera);
    view.rgb.resize(frame.rgb.pixels.size());
    for (std::size_t p = 0; p < view.rgb.size(); ++p) view.rgb[p] = frame.rgb.pixels[p] / 255.f;
    if (!input.masks.empty()) {
      const sdk::LabelImage& labels = input.masks[i].labels;
      CCGS_CHECK_INPUT(labels.width == frame.rgb.width && labels.height == frame.rgb.height && labels.channels == 1,
                       "optimiser: masks of frame '" << frame.name << "' are " << labels.width << "x" << labels.height
                                                     << "x" << labels.channels << ", the image is "
                                                     << frame.rgb.width << "x" << frame.rgb.height);
      view.classes.resize(labels.pixels.size());
      for (std::size_t p = 0; p < labels.pixels.size(); ++p) {
        const sdk::label_t l = labels.pixels[p];
        view.classes[p] = (l == sdk::kNoObject && options_.l2d_ignore_unlabelled) ? -1 : ClassIndex(classes_, l);
      }
    }
  }
  InitialField init = InitializeField(*cloud, classes_, options_.sh_degree, options_.identity_dim,
                                      options_.max_initial_gaussians, options_.seed);
  state_.field = std::move(init.field);
  state_.ResetAuxiliary();
  state_.targets = std::move(init.targets);
  classifier_ = std::move(init.classifier);
  m_classifier_w_.m.assign(classifier_.weights.size(), 0.f);
  m_classifier_w_.v.assign(classifier_.weights.size(), 0.f);
  m_classifier_b_.m.assign(classifier_.bias.size(), 0.f);
  m_classifier_b_.v.assign(classifier_.bias.size(), 0.f);
  extent_ = SceneExtent(input.frames, state_.field.means);
  initial_count_ = state_.size();
  forward_.device = device_;
  if (options_.plane_regularization || options_.split_projection) RefitPlanes();
}

int Trainer::active_sh_degree() const {
  return std::min(options_.sh_degree, iteration_ / options_.ShIncreaseInterval());
}

void Trainer::RefitPlanes() {
  state_.planes = FitLocalPlanes(state_.field.means.data(), state_.size(), state_.targets.data(), options_.plane_knn,
                                 background_class_);
}

std::size_t Trainer::bytes() const {
  std::size_t total = forward_.bytes();
  auto add = [&](const auto& v) { total += v.size() * sizeof(v[0]); };
  const sdk::GaussianField& f = state_.field;
  add(f.means), add(f.log_scales), add(f.rotations), add(f.opacity_logits), add(f.sh), add(f.identity);
  add(f.labels), add(state_.targets), add(state_.planes.points), add(state_.planes.normals);
  for (const AdamMoments* m : {&state_.m_means, &state_.m_log_scales, &state_.m_rotations, &state_.m_opacity,
                               &state_.m_sh, &state_.m_identity}) {
    add(m->m), add(m->v);
  }
  add(color_), add(features_), add(v_color_), add(v_features_image_), add(v_means_), add(v_log_scales_);
  add(v_rotations_), add(v_opacity_), add(v_sh_), add(v_identity_), add(v_means2d_);
  for (const View& v : views_) add(v.rgb), add(v.classes);
  return total;
}

void Trainer::Render(const View& view) {
  const int d = options_.identity_dim;
  const std::size_t pixels = static_cast<std::size_t>(view.camera.width) * view.camera.height;
  color_.resize(pixels * 3);
  features_.resize(pixels * d);
  render::RenderOptions ropts;
  ropts.background = options_.background;
  render::RenderOutputs outputs;
  outputs.color = color_.data();
  outputs.features = features_.data();
  render::Forward(device_, view.camera, render::ViewOf(state_.field, active_sh_degree()), ropts, outputs, &forward_);
}

void Trainer::Step() {
  if (order_.empty() || iteration_ % static_cast<int>(views_.size()) == 0) {
    order_.resize(views_.size());
    std::iota(order_.begin(), order_.end(), 0);
    std::shuffle(order_.begin(), order_.end(), rng_);
  }
  const View& view = views_[order_[iteration_ % views_.size()]];
  const int w = view.camera.width, h = view.camera.height, d = options_.identity_dim;
  const std::int64_t n = state_.size();
  const std::size_t pixels = static_cast<std::size_t>(w) * h;
  Render(view);

  // Image loss.
  const ImageLoss image = ImageLossAndGradient(sdk::ImageView<float>(w, h, 3, color_.data()),
                                               sdk::ImageView<float>(w, h, 3, view.rgb.data()), options_.lambda_dssim,
                                               &v_color_);
  losses_ = {};
  losses_.image = image.total;
  losses_.l1 = image.l1;
  losses_.ssim = image.ssim;
  v_classifier_w_.assign(classifier_.weights.size(), 0.f);
  v_classifier_b_.assign(classifier_.bias.size(), 0.f);
  // L_2d on the rendered identity features.
  v_features_image_.assign(pixels * d, 0.f);
  if (!view.classes.empty() && options_.w_2d > 0) {
    losses_.l2d = IdentityCrossEntropy(features_.data(), static_cast<std::int64_t>(pixels), view.classes.data(),
                                       classifier_, options_.w_2d, v_features_image_.data(), v_classifier_w_.data(),
                                       v_classifier_b_.data());
  }

  // Backward through the rasteriser.
  v_means_.resize(n * 3);
  v_log_scales_.resize(n * 3);
  v_rotations_.resize(n * 4);
  v_opacity_.resize(n);
  v_sh_.resize(state_.field.sh.size());
  v_identity_.resize(n * d);
  v_means2d_.resize(n * 2);
  render::OutputGradients og;
  og.v_color = v_color_.data();
  og.v_features = v_features_image_.data();
  render::GaussianGradients gg;
  gg.v_means = v_means_.data();
  gg.v_log_scales = v_log_scales_.data();
  gg.v_quats = v_rotations_.data();
  gg.v_opacity_logits = v_opacity_.data();
  gg.v_sh = v_sh_.data();
  gg.v_features = v_identity_.data();
  gg.v_means2d = v_means2d_.data();
  render::Backward(render::ViewOf(state_.field, active_sh_degree()), forward_, og, gg);

  // L_3d on a random sample of Gaussians (all when l3d_samples is 0 or exceeds N).
  if (options_.w_3d > 0 && n > 0) {
    const std::int64_t samples = options_.l3d_samples == 0 ? n : std::min<std::int64_t>(n, options_.l3d_samples);
    sample_ids_.resize(samples);
    if (samples == n) {
      std::iota(sample_ids_.begin(), sample_ids_.end(), 0);
    } else {
      std::uniform_int_distribution<std::int64_t> pick(0, n - 1);
      for (auto& id : sample_ids_) id = pick(rng_);
    }
    sample_features_.resize(samples * d);
    sample_targets_.resize(samples);
    sample_grads_.resize(samples * d);
    for (std::int64_t j = 0; j < samples; ++j) {
      const std::int64_t i = sample_ids_[j];
      std::copy_n(state_.field.identity.data() + i * d, d, sample_features_.data() + j * d);
      sample_targets_[j] = state_.targets[i];
    }
    losses_.l3d = IdentityCrossEntropy(sample_features_.data(), samples, sample_targets_.data(), classifier_,
                                       options_.w_3d, sample_grads_.data(), v_classifier_w_.data(),
                                       v_classifier_b_.data());
    for (std::int64_t j = 0; j < samples; ++j) {
      const std::int64_t i = sample_ids_[j];
      for (int c = 0; c < d; ++c) v_identity_[i * d + c] += sample_grads_[j * d + c];
    }
  }
  // L_plane on the centres.
  if (options_.plane_regularization && options_.w_plane > 0) {
    losses_.plane = PlaneLoss(state_.field.means.data(), n, state_.planes, options_.w_plane, v_means_.data());
  }
  losses_.total = losses_.image + options_.w_plane * losses_.plane * (options_.plane_regularization ? 1 : 0) +
                  options_.w_2d * losses_.l2d + options_.w_3d * losses_.l3d;

  // Densification statistics (before the parameters move).
  const std::int32_t* radii = forward_.radii.data();
  for (std::int64_t i = 0; i < n; ++i) {
    if (radii[i] <= 0) continue;
    state_.grad_accum[i] += render::ScreenGradientNorm(v_means2d_[i * 2], v_means2d_[i * 2 + 1], w, h);
    state_.grad_count[i] += 1.f;
    state_.max_radii[i] = std::max(state_.max_radii[i], static_cast<float>(radii[i]));
  }
  AdamUpdates();
  ++iteration_;
  Schedules();
}

void Trainer::AdamUpdates() {
  const std::int64_t step = iteration_ + 1;
  auto at = [&](double lr) { return render::MakeAdamStep<float>(static_cast<float>(lr), step); };
  const double lr_pos = extent_ * ExponentialRate(options_.lr_position_init, options_.lr_position_final, iteration_,
                                                  options_.iterations);
  sdk::GaussianField& f = state_.field;
  AdamArray(at(lr_pos), v_means_, &f.means, &state_.m_means);
  AdamArray(at(options_.lr_scaling), v_log_scales_, &f.log_scales, &state_.m_log_scales);
  AdamArray(at(options_.lr_rotation), v_rotations_, &f.rotations, &state_.m_rotations);
  AdamArray(at(options_.lr_opacity), v_opacity_, &f.opacity_logits, &state_.m_opacity);
  AdamArray(at(options_.lr_identity), v_identity_, &f.identity, &state_.m_identity);
  // SH: the DC coefficient and the rest have different rates. Coefficients above the active degree
  // have zero gradients and zero moments, so Adam would leave them as they are: skip them.
  const int k = f.sh_coefficients();
  const int active = sdk::ShCoefficientCount(active_sh_degree());
  const auto dc = at(options_.lr_sh_dc), rest = at(options_.lr_sh_rest);
  const std::int64_t n = state_.size();
  core::ParallelForRange(n, 1024, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i) {
      for (int j = 0; j < active * 3; ++j) {
        const std::size_t e = static_cast<std::size_t>(i) * k * 3 + j;
        render::AdamUpdate(j < 3 ? dc : rest, v_sh_[e], &f.sh[e], &state_.m_sh.m[e], &state_.m_sh.v[e]);
      }
    }
  });
  AdamArray(at(options_.lr_classifier), v_classifier_w_, &classifier_.weights, &m_classifier_w_);
  AdamArray(at(options_.lr_classifier), v_classifier_b_, &classifier_.bias, &m_classifier_b_);
}

void Trainer::Schedules() {
  const int it = iteration_;  // iterations done, as 3DGS counts
  const int from = options_.DensifyFrom(), until = options_.DensifyUntil();
  const int interval = options_.DensificationInterval();
  const int reset = options_.OpacityResetInterval();
  if (it < until) {
    if (it > from && it % interval == 0) {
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
      const DensifyResult r = Densify(&state_, dopts, &rng_);
      densify_totals_.cloned += r.cloned;
      densify_totals_.split += r.split;
      densify_totals_.pruned += r.pruned;
    }
    if (it % reset == 0) ResetOpacity(&state_);
  }
  if ((options_.plane_regularization || options_.split_projection) &&
      it % options_.PlaneRefitInterval() == 0) {
    RefitPlanes();
  }
}

sdk::GaussianField Trainer::Field() const {
  sdk::GaussianField field = state_.field;
  const int d = classifier_.dim, k = classifier_.classes;
  field.classifier_weights = classifier_.weights;
  field.classifier_bias = classifier_.bias;
  field.class_labels = classes_;
  const std::int64_t n = state_.size();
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

void RunOptimization(const OptimizerOptions& options, const sdk::OptimizationInput& input,
                     const sdk::ProgressCallback& progress, sdk::GaussianField* field, sdk::StageSummary* summary) {
  core::Timer timer;
  Trainer trainer(options, input);
  const double setup_seconds = timer.Seconds();
  bool stopped = false;
  for (int i = 0; i < options.iterations; ++i) {
    trainer.Step();
    const bool report = trainer.iteration() % options.progress_interval == 0 || trainer.iteration() == options.iterations;
    if (report) {
      sdk::ProgressEvent event;
      event.step = "optimise";
      event.done = trainer.iteration();
      event.total = options.iterations;
      const IterationLosses& l = trainer.losses();
      event.figures = {{"loss", l.total}, {"l1", l.l1}, {"l2d", l.l2d}, {"l3d", l.l3d}, {"plane", l.plane},
                       {"gaussians", static_cast<double>(trainer.gaussian_count())}};
      if (!sdk::ReportProgress(progress, event)) {
        stopped = true;
        break;
      }
    }
  }
  *field = trainer.Field();
  const double seconds = timer.Seconds();
  const IterationLosses& l = trainer.losses();
  summary->stopped_early = stopped;
  summary->figures = {{"iterations", static_cast<double>(trainer.iteration())},
                      {"seconds", seconds},
                      {"setup_seconds", setup_seconds},
                      {"seconds_per_iteration", trainer.iteration() > 0 ? (seconds - setup_seconds) / trainer.iteration() : 0},
                      {"loss_total", l.total},
                      {"loss_image", l.image},
                      {"loss_l1", l.l1},
                      {"ssim_train", l.ssim},
                      {"loss_2d", l.l2d},
                      {"loss_3d", l.l3d},
                      {"loss_plane", l.plane},
                      {"gaussians", static_cast<double>(trainer.gaussian_count())},
                      {"classes", static_cast<double>(trainer.classes().size())},
                      {"cloned", static_cast<double>(trainer.densify_totals().cloned)},
                      {"split", static_cast<double>(trainer.densify_totals().split)},
                      {"pruned", static_cast<double>(trainer.densify_totals().pruned)},
                      {"state_bytes", static_cast<double>(trainer.bytes())},
                      {"peak_memory_bytes", static_cast<double>(core::PeakMemoryBytes())}};
  std::ostringstream brief;
  brief << trainer.iteration() << " iterations in " << seconds << " s, " << trainer.gaussian_count()
        << " Gaussians, loss " << l.total << (stopped ? " (stopped early)" : "");
  summary->brief = brief.str();
}

}  // namespace ccgs::optim
