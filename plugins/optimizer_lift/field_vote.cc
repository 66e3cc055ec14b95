#include "plugins/optimizer_lift/field_vote.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <random>
#include <stdexcept>

#include "framework/algorithms/point_index.h"
#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "framework/core/timer.h"
#include "framework/render/class_slots_impl.h"

namespace ccgs::lift {

void VoteOptions::Check() const {
  if (!(min_share > 0 && min_share <= 1)) throw std::invalid_argument("option 'min_share' must be in (0, 1]");
  if (!(min_weight >= 0) || !std::isfinite(min_weight)) throw std::invalid_argument("option 'min_weight' must be >= 0");
  if (!(w_3d >= 0) || !std::isfinite(w_3d)) throw std::invalid_argument("option 'w_3d' must be >= 0");
  if (neighbours_3d < 1 || neighbours_3d > kMaxNeighbours3d)
    throw std::invalid_argument("option 'neighbours_3d' must be between 1 and " + std::to_string(kMaxNeighbours3d));
  if (!(radius_3d > 0) || !std::isfinite(radius_3d)) throw std::invalid_argument("option 'radius_3d' must be > 0");
  if (identity_dim < 1 || identity_dim > render::kMaxFeatureDim)
    throw std::invalid_argument("option 'identity_dim' must be between 1 and " +
                                std::to_string(render::kMaxFeatureDim));
}

std::vector<float> IdentityCodes(int count, int dim, std::uint64_t seed) {
  std::vector<float> codes(static_cast<std::size_t>(count) * dim, 0.f);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int k = 0; k < count; ++k) {
    std::vector<double> v(dim);
    double norm = 0;
    // Gram-Schmidt against the earlier codes while they do not yet span the space; repeated
    // draws guard against a degenerate one (never seen in practice).
    for (int attempt = 0; attempt < 8; ++attempt) {
      for (auto& x : v) x = normal(rng);
      if (k < dim) {
        for (int j = 0; j < k; ++j) {
          double dot = 0;
          for (int d = 0; d < dim; ++d) dot += v[d] * codes[static_cast<std::size_t>(j) * dim + d];
          for (int d = 0; d < dim; ++d) v[d] -= dot * codes[static_cast<std::size_t>(j) * dim + d];
        }
      }
      norm = 0;
      for (double x : v) norm += x * x;
      if (norm > 1e-8) break;
    }
    const double inv = 1.0 / std::sqrt(std::max(norm, 1e-12));
    for (int d = 0; d < dim; ++d) codes[static_cast<std::size_t>(k) * dim + d] = static_cast<float>(v[d] * inv);
  }
  return codes;
}

FieldVote::FieldVote(const sdk::GaussianField& field, const VoteOptions& options)
    : field_(field), options_(options), n_(static_cast<std::int64_t>(field.size())) {
  options_.Check();
  device_ = core::ResolveDevice(options_.device);
  state_.profile = &forward_split_;
  slot_label_.assign(static_cast<std::size_t>(n_) * kSlots, render::kFreeClassSlot);
  slot_weight_.assign(static_cast<std::size_t>(n_) * kSlots, 0.f);
  other_.assign(static_cast<std::size_t>(n_), 0.f);
  if (device_.is_cuda()) {
    for (auto* a : {&device_weight_, &device_other_, &means_, &log_scales_, &rotations_, &opacity_logits_, &sh_})
      a->SetDevice(device_);
    device_label_.SetDevice(device_);
    device_class_.SetDevice(device_);
    device_label_.CopyFromHost(slot_label_.data(), slot_label_.size());
    device_weight_.CopyFromHost(slot_weight_.data(), slot_weight_.size());
    device_other_.CopyFromHost(other_.data(), other_.size());
    means_.CopyFromHost(field.means.data(), field.means.size());
    log_scales_.CopyFromHost(field.log_scales.data(), field.log_scales.size());
    rotations_.CopyFromHost(field.rotations.data(), field.rotations.size());
    opacity_logits_.CopyFromHost(field.opacity_logits.data(), field.opacity_logits.size());
    // Weights do not depend on colour: only the degree-0 coefficients go to the device.
    const std::size_t k = static_cast<std::size_t>(field.sh_coefficients());
    std::vector<float> dc(static_cast<std::size_t>(n_) * 3);
    for (std::size_t i = 0; i < static_cast<std::size_t>(n_); ++i)
      for (int c = 0; c < 3; ++c) dc[i * 3 + c] = field.sh[i * k * 3 + c];
    sh_.CopyFromHost(dc.data(), dc.size());
  }
}

void FieldVote::AddView(const sdk::Camera& camera, const sdk::LabelImage& labels, const std::string& view_name) {
  core::Timer timer;
  const std::string name = view_name.empty() ? "view " + std::to_string(views_) : view_name;
  CCGS_CHECK_INPUT(labels.width == camera.width && labels.height == camera.height && labels.channels == 1 &&
                       labels.pixels.size() == labels.pixel_count(),
                   name << ": the id image is " << labels.width << "x" << labels.height << "x" << labels.channels
                        << ", the camera " << camera.width << "x" << camera.height);
  // Weights do not depend on colour: the view is rendered at SH degree 0 without features.
  render::GaussianParams g;
  g.count = n_;
  g.sh_degree = 0;
  if (device_.is_cuda()) {
    g.means = means_.data();
    g.log_scales = log_scales_.data();
    g.quats = rotations_.data();
    g.opacity_logits = opacity_logits_.data();
    g.sh = sh_.data();
    g.sh_coefficients = 1;
  } else {
    g = render::ViewOf(field_, /*active_sh_degree=*/0);
    g.features = nullptr;
    g.feature_dim = 0;
  }
  render::RenderOptions tile_lists_only;
  tile_lists_only.blend = false;  // AddBlendWeights walks the lists itself
  render::Forward(device_, render::RenderCamera::FromSdk(camera), g, tile_lists_only, render::RenderOutputs{}, &state_);
  render::SynchronizeDevice(device_);
  forward_seconds_ += timer.Seconds();
  tile_entries_ += state_.intersection_count;
  pixel_class_.resize(labels.pixels.size());
  for (std::size_t p = 0; p < labels.pixels.size(); ++p)
    pixel_class_[p] = labels.pixels[p] == sdk::kNoObject && !options_.count_unmasked ? -1 : labels.pixels[p];
  const std::int32_t* classes = pixel_class_.data();
  render::ClassSlots slots{slot_label_.data(), slot_weight_.data(), other_.data(), kSlots};
  if (device_.is_cuda()) {
    device_class_.CopyFromHost(pixel_class_.data(), pixel_class_.size());
    classes = device_class_.data();
    slots = {device_label_.data(), device_weight_.data(), device_other_.data(), kSlots};
    host_stale_ = true;
  }
  const render::BlendWeightCost cost = render::AddBlendWeights(state_, classes, slots);
  weight_seconds_ += cost.sum_seconds;
  merge_seconds_ += cost.merge_seconds;
  scratch_bytes_ = std::max(scratch_bytes_, cost.scratch_bytes);
  ++views_;
  seconds_ += timer.Seconds();
}

void FieldVote::SyncSlots() const {
  if (!host_stale_) return;
  slot_label_ = device_label_.ToHost();
  slot_weight_ = device_weight_.ToHost();
  other_ = device_other_.ToHost();
  host_stale_ = false;
}

void FieldVote::AddPointCloud(const sdk::SegmentedPointCloud& cloud) {
  core::Timer timer;
  CCGS_CHECK(cloud_label_.empty() && cloud_points_ == 0, "FieldVote::AddPointCloud: called twice");
  CCGS_CHECK_INPUT(cloud.xyz.size() == cloud.labels.size() * 3, "segmented point cloud: " << cloud.xyz.size() / 3
                                                                 << " points for " << cloud.labels.size() << " labels");
  if (!(options_.w_3d > 0)) return;
  std::vector<float> xyz;
  std::vector<sdk::label_t> labels;
  for (std::size_t i = 0; i < cloud.labels.size(); ++i) {
    if (cloud.labels[i] == sdk::kNoObject && !options_.count_unmasked) continue;
    xyz.insert(xyz.end(), cloud.xyz.begin() + static_cast<std::ptrdiff_t>(i * 3),
               cloud.xyz.begin() + static_cast<std::ptrdiff_t>(i * 3 + 3));
    labels.push_back(cloud.labels[i]);
  }
  cloud_points_ = static_cast<std::int64_t>(labels.size());
  if (labels.size() < 2) return;
  const algorithms::PointIndex index(xyz);
  cloud_radius_ = options_.radius_3d * algorithms::MedianSpacing(index, xyz);
  if (!(cloud_radius_ > 0)) return;  // the points coincide
  const float radius2 = static_cast<float>(cloud_radius_ * cloud_radius_);
  const int k = static_cast<int>(options_.neighbours_3d);
  cloud_label_.assign(static_cast<std::size_t>(n_) * kSlots, render::kFreeClassSlot);
  cloud_share_.assign(static_cast<std::size_t>(n_) * kSlots, 0.f);
  std::atomic<std::int64_t> supported{0};
  core::ParallelForRange(n_, 1024, [&](std::int64_t begin, std::int64_t end) {
    std::uint32_t idx[kMaxNeighbours3d];
    float d2[kMaxNeighbours3d];
    std::pair<int, sdk::label_t> count[kMaxNeighbours3d];  // (-count, label): most first, then smaller id
    std::int64_t local = 0;
    for (std::int64_t i = begin; i < end; ++i) {
      const int found = index.Nearest(field_.means.data() + i * 3, k, idx, d2);
      int within = 0, distinct = 0;
      for (int q = 0; q < found && d2[q] <= radius2; ++q, ++within) {
        const sdk::label_t label = labels[idx[q]];
        int c = 0;
        while (c < distinct && count[c].second != label) ++c;
        if (c == distinct) count[distinct++] = {0, label};
        --count[c].first;
      }
      if (within == 0) continue;
      ++local;
      std::sort(count, count + distinct);
      for (int c = 0; c < std::min(distinct, kSlots); ++c) {
        cloud_label_[static_cast<std::size_t>(i) * kSlots + c] = count[c].second;
        cloud_share_[static_cast<std::size_t>(i) * kSlots + c] = static_cast<float>(-count[c].first) / within;
      }
    }
    supported += local;
  });
  cloud_supported_ = supported;
  seconds_ += timer.Seconds();
}

int FieldVote::Shares(std::int64_t i, sdk::label_t* labels, double* shares, double* total) const {
  SyncSlots();
  const sdk::label_t* label = slot_label_.data() + static_cast<std::size_t>(i) * kSlots;
  const float* weight = slot_weight_.data() + static_cast<std::size_t>(i) * kSlots;
  double sum = other_[i];
  for (int s = 0; s < kSlots && label[s] != render::kFreeClassSlot; ++s) sum += weight[s];
  *total = sum;
  int n = 0;
  if (sum > 0) {
    for (int s = 0; s < kSlots && label[s] != render::kFreeClassSlot; ++s, ++n) {
      labels[n] = label[s];
      shares[n] = weight[s] / sum;
    }
  }
  const sdk::label_t* near = cloud_label_.empty() ? nullptr : cloud_label_.data() + static_cast<std::size_t>(i) * kSlots;
  if (!near || near[0] == render::kFreeClassSlot) return n;
  const double w = options_.w_3d;
  for (int q = 0; q < n; ++q) shares[q] /= 1 + w;
  const float* near_share = cloud_share_.data() + static_cast<std::size_t>(i) * kSlots;
  for (int s = 0; s < kSlots && near[s] != render::kFreeClassSlot; ++s) {
    int q = 0;
    while (q < n && labels[q] != near[s]) ++q;
    if (q == n) labels[n] = near[s], shares[n++] = 0;
    shares[q] += w * near_share[s] / (1 + w);
  }
  return n;
}

sdk::label_t FieldVote::Best(std::int64_t i, double* share, double* total) const {
  SyncSlots();
  const sdk::label_t* label = slot_label_.data() + static_cast<std::size_t>(i) * kSlots;
  const float* weight = slot_weight_.data() + static_cast<std::size_t>(i) * kSlots;
  double sum = other_[i];
  int best = -1;
  for (int s = 0; s < kSlots && label[s] != render::kFreeClassSlot; ++s) {
    sum += weight[s];
    if (best < 0 || weight[s] > weight[best] || (weight[s] == weight[best] && label[s] < label[best])) best = s;
  }
  if (total) *total = sum;
  if (share) *share = best >= 0 && sum > 0 ? weight[best] / sum : 0.0;
  return best >= 0 ? label[best] : sdk::kNoObject;
}

VoteSummary FieldVote::Finish(sdk::GaussianField* out) {
  core::Timer timer;
  CCGS_CHECK(out && static_cast<std::int64_t>(out->size()) == n_, "FieldVote::Finish: the field has "
                                                                     << (out ? out->size() : 0) << " Gaussians, the vote "
                                                                     << n_);
  VoteSummary summary;
  summary.gaussians = n_;
  summary.views = views_;
  std::vector<sdk::label_t> labels(static_cast<std::size_t>(n_), sdk::kNoObject);
  enum Kind : char { kUnseen, kWeak, kAmbiguous, kBackground, kLabelled };
  std::vector<char> kind(static_cast<std::size_t>(n_), kUnseen);
  sdk::label_t ids[2 * kSlots];
  double shares[2 * kSlots];
  for (std::int64_t i = 0; i < n_; ++i) {
    double total = 0;
    const int count = Shares(i, ids, shares, &total);
    if (!(total > 0)) continue;
    int top = 0;
    for (int q = 1; q < count; ++q)
      if (shares[q] > shares[top] || (shares[q] == shares[top] && ids[q] < ids[top])) top = q;
    const sdk::label_t best = count > 0 ? ids[top] : sdk::kNoObject;
    const double share = count > 0 ? shares[top] : 0.0;
    ++summary.seen;
    if (total < options_.min_weight) {
      kind[i] = kWeak, ++summary.weak;
    } else if (share < options_.min_share) {
      kind[i] = kAmbiguous, ++summary.ambiguous;
    } else if (best == sdk::kNoObject) {
      kind[i] = kBackground, ++summary.background;
    } else {
      kind[i] = kLabelled, ++summary.labelled;
      labels[i] = best;
    }
  }
  summary.unseen = n_ - summary.seen;
  summary.cloud_points = cloud_points_;
  summary.cloud_supported = cloud_supported_;
  summary.cloud_radius = cloud_radius_;

  std::vector<sdk::label_t> classes(labels);
  std::sort(classes.begin(), classes.end());
  classes.erase(std::unique(classes.begin(), classes.end()), classes.end());
  if (!classes.empty() && classes.front() == sdk::kNoObject) classes.erase(classes.begin());
  summary.classes = static_cast<int>(classes.size());

  const int dim = static_cast<int>(options_.identity_dim);
  const int k = summary.classes;
  const std::vector<float> codes = IdentityCodes(k, dim, static_cast<std::uint64_t>(options_.seed));
  auto code_of = [&](sdk::label_t label) -> const float* {
    const auto it = std::lower_bound(classes.begin(), classes.end(), label);
    return it != classes.end() && *it == label ? codes.data() + static_cast<std::size_t>(it - classes.begin()) * dim
                                               : nullptr;
  };
  out->identity_dim = dim;
  out->identity.assign(static_cast<std::size_t>(n_) * dim, 0.f);
  core::ParallelForRange(n_, 4096, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i) {
      float* s = out->identity.data() + static_cast<std::size_t>(i) * dim;
      if (kind[i] == kLabelled) {
        const float* c = code_of(labels[i]);
        std::copy(c, c + dim, s);
      } else if (kind[i] == kWeak || kind[i] == kAmbiguous) {
        // Rendered, such a Gaussian adds each object in proportion to its share of it.
        sdk::label_t id[2 * kSlots];
        double share[2 * kSlots];
        double total = 0;
        const int count = Shares(i, id, share, &total);
        for (int q = 0; q < count; ++q) {
          const float* c = code_of(id[q]);
          if (!c) continue;
          const float f = static_cast<float>(share[q]);
          for (int d = 0; d < dim; ++d) s[d] += f * c[d];
        }
      }
    }
  });
  out->labels = std::move(labels);
  out->class_labels = classes;
  out->classifier_weights.resize(codes.size());
  for (std::size_t j = 0; j < codes.size(); ++j) out->classifier_weights[j] = 10.f * codes[j];
  out->classifier_bias.assign(classes.size(), 0.f);
  seconds_ += timer.Seconds();
  summary.seconds = seconds_;
  summary.forward_seconds = forward_seconds_;
  summary.forward_split = forward_split_.totals();
  summary.weight_seconds = weight_seconds_;
  summary.merge_seconds = merge_seconds_;
  summary.tile_entries = tile_entries_;
  summary.device = device_.ToString();
  summary.vote_bytes = slot_label_.size() * sizeof(sdk::label_t) + slot_weight_.size() * sizeof(float) +
                       other_.size() * sizeof(float) + cloud_label_.size() * sizeof(sdk::label_t) +
                       cloud_share_.size() * sizeof(float) + pixel_class_.capacity() * sizeof(std::int32_t) +
                       scratch_bytes_ + state_.bytes() + device_label_.bytes() + device_weight_.bytes() +
                       device_other_.bytes() + device_class_.bytes() + means_.bytes() + log_scales_.bytes() +
                       rotations_.bytes() + opacity_logits_.bytes() + sh_.bytes();
  return summary;
}

}  // namespace ccgs::lift
