#include "plugins/optimizer_lift/field_vote.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "framework/core/timer.h"

namespace ccgs::lift {

void VoteOptions::Check() const {
  if (!(min_share > 0 && min_share <= 1)) throw std::invalid_argument("option 'min_share' must be in (0, 1]");
  if (!(min_weight >= 0) || !std::isfinite(min_weight)) throw std::invalid_argument("option 'min_weight' must be >= 0");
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
  slot_label_.assign(static_cast<std::size_t>(n_) * kSlots, -1);
  slot_weight_.assign(static_cast<std::size_t>(n_) * kSlots, 0.f);
  other_.assign(static_cast<std::size_t>(n_), 0.f);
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
  g.means = field_.means.data();
  g.log_scales = field_.log_scales.data();
  g.quats = field_.rotations.data();
  g.opacity_logits = field_.opacity_logits.data();
  g.sh = field_.sh.data();
  g.sh_coefficients = field_.sh_coefficients();
  g.sh_degree = 0;
  render::Forward(core::Device{}, render::RenderCamera::FromSdk(camera), g, render::RenderOptions{},
                  render::RenderOutputs{}, &state_);
  forward_seconds_ += timer.Seconds();
  tile_entries_ += state_.intersection_count;
  const std::int32_t* classes = labels.pixels.data();
  if (!options_.count_unmasked) {
    pixel_class_.resize(labels.pixels.size());
    for (std::size_t p = 0; p < labels.pixels.size(); ++p)
      pixel_class_[p] = labels.pixels[p] == sdk::kNoObject ? -1 : labels.pixels[p];
    classes = pixel_class_.data();
  }
  const double before_weights = timer.Seconds();
  render::SumBlendWeights(state_, classes, &tiles_);
  const double before_merge = timer.Seconds();
  weight_seconds_ += before_merge - before_weights;

  // Merge in tile order, each thread owning a range of Gaussians: a Gaussian's sums arrive in the
  // same order whatever the thread count, so the result is deterministic.
  const int shards = std::max(1, core::ThreadCount());
  core::ParallelFor(shards, [&](std::int64_t shard) {
    const std::int64_t lo = n_ * shard / shards, hi = n_ * (shard + 1) / shards;
    for (const auto& tile : tiles_)
      for (const render::ClassWeight& c : tile) {
        if (c.gaussian < lo || c.gaussian >= hi) continue;
        sdk::label_t* label = slot_label_.data() + static_cast<std::size_t>(c.gaussian) * kSlots;
        float* weight = slot_weight_.data() + static_cast<std::size_t>(c.gaussian) * kSlots;
        int s = 0;
        while (s < kSlots && label[s] != c.pixel_class && label[s] != -1) ++s;
        if (s == kSlots) {
          other_[c.gaussian] += c.weight;
          continue;
        }
        label[s] = c.pixel_class;
        weight[s] += c.weight;
      }
  });
  ++views_;
  const double seconds = timer.Seconds();
  merge_seconds_ += seconds - before_merge;
  seconds_ += seconds;
}

sdk::label_t FieldVote::Best(std::int64_t i, double* share, double* total) const {
  const sdk::label_t* label = slot_label_.data() + static_cast<std::size_t>(i) * kSlots;
  const float* weight = slot_weight_.data() + static_cast<std::size_t>(i) * kSlots;
  double sum = other_[i];
  int best = -1;
  for (int s = 0; s < kSlots && label[s] != -1; ++s) {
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
  for (std::int64_t i = 0; i < n_; ++i) {
    double share = 0, total = 0;
    const sdk::label_t best = Best(i, &share, &total);
    if (!(total > 0)) continue;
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
        // Rendered, such a Gaussian adds each object in proportion to what it saw of it.
        const sdk::label_t* label = slot_label_.data() + static_cast<std::size_t>(i) * kSlots;
        const float* weight = slot_weight_.data() + static_cast<std::size_t>(i) * kSlots;
        double total = 0;
        Best(i, nullptr, &total);
        for (int q = 0; q < kSlots && label[q] != -1; ++q) {
          const float* c = code_of(label[q]);
          if (!c) continue;
          const float f = static_cast<float>(weight[q] / total);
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
  summary.weight_seconds = weight_seconds_;
  summary.merge_seconds = merge_seconds_;
  summary.tile_entries = tile_entries_;
  std::size_t tile_bytes = 0;
  for (const auto& t : tiles_) tile_bytes += t.capacity() * sizeof(render::ClassWeight);
  summary.vote_bytes = slot_label_.size() * sizeof(sdk::label_t) + slot_weight_.size() * sizeof(float) +
                       other_.size() * sizeof(float) + pixel_class_.capacity() * sizeof(std::int32_t) + tile_bytes +
                       state_.bytes();
  return summary;
}

}  // namespace ccgs::lift
