// Lifting 2D masks onto a fixed Gaussian field by a closed-form vote: for every training view,
// each Gaussian's blend weight alpha * T (from the project's rasteriser, the same forward pass
// training uses) is summed per consistent mask id it lands on; a Gaussian takes the id with the
// largest share of its total weight when that share and the total pass thresholds. The segmented
// point cloud P^s, when given, adds 3D evidence as the paper's L_3d does beside L_2d: the labels of
// each Gaussian's nearest P^s points, weighed by `w_3d` against the views' shares. Geometry and
// colour are never touched. The body of the org.ccgs.optimizer.lift plugin, shared with its tests
// and benchmark.
//
//   FieldVote vote(field, options);
//   for (view ...) vote.AddView(camera, mask_labels);
//   vote.AddPointCloud(segmented_cloud);           // optional
//   VoteSummary summary = vote.Finish(&field);   // labels, identity encodings and classifier
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "ccgs/sdk/options.h"
#include "ccgs/sdk/types.h"
#include "framework/render/rasterizer.h"

namespace ccgs::lift {

inline constexpr int kMaxNeighbours3d = 64;  // the most P^s neighbours a Gaussian may consult

struct VoteOptions {
  // A Gaussian takes its best id when at least this share of its total weight lands on it.
  double min_share = 0.5;
  // ... and when its total weight over every view, in pixels' worth of alpha * T, is at least this.
  double min_weight = 0.05;
  // Pixels no mask covers vote for "no object" (a Gaussian mostly seen there stays unlabelled).
  // Off by default: automatic masks leave holes on objects, which would unlabel their Gaussians.
  bool count_unmasked = false;
  // Weight of the segmented point cloud's labels (AddPointCloud) against the views': a Gaussian's
  // share of an id is (its share of the blend weight + w_3d x the share of its P^s neighbours
  // carrying the id) / (1 + w_3d); 0: the views alone. Gaussians near a surface then take the
  // label of the points there rather than of what lies in front of or behind them in the views.
  double w_3d = 1.0;
  // A Gaussian's P^s neighbours: its up to `neighbours_3d` nearest points within `radius_3d` x the
  // cloud's spacing (the median distance of a point to its nearest other point).
  std::int64_t neighbours_3d = 8;
  double radius_3d = 4.0;
  // Length of the identity encoding written for each Gaussian (one code per object id).
  std::int64_t identity_dim = 16;
  std::int64_t seed = 1;  // of the identity codes beyond the first identity_dim (orthonormal) ones
  // Where the forward passes and the vote run: cpu | cuda | cuda:N | auto (core::ResolveDevice).
  std::string device = "cpu";
  // Throws std::invalid_argument naming the option.
  void Check() const;
};

// What the vote found, Gaussian by Gaussian (every Gaussian is in exactly one of the last five).
struct VoteSummary {
  std::int64_t gaussians = 0;
  int views = 0;
  std::int64_t seen = 0;        // some weight in some view
  std::int64_t labelled = 0;    // took an object id
  std::int64_t ambiguous = 0;   // enough weight, but no id reached min_share
  std::int64_t weak = 0;        // seen, total weight below min_weight
  std::int64_t background = 0;  // the largest share was "no object"
  std::int64_t unseen = 0;      // no weight in any view
  std::int64_t cloud_points = 0;     // labelled P^s points the 3D evidence came from (0: none given)
  std::int64_t cloud_supported = 0;  // Gaussians with at least one of them within the radius
  double cloud_radius = 0;           // that radius, scene units
  int classes = 0;              // distinct object ids given to Gaussians
  double seconds = 0;           // in AddView and Finish, of which:
  double forward_seconds = 0;   //   the rasteriser's forward pass, of which by step:
  std::vector<std::pair<std::string, double>> forward_split;  //   project, sort, blend_forward
  double weight_seconds = 0;    //   the blend-weight pass over its tile lists
  double merge_seconds = 0;     //   adding the sums into the per-Gaussian slots (CPU)
  std::string device;           // where it ran
  std::int64_t tile_entries = 0;  // Gaussian-tile pairs over all views (the blend work)
  std::size_t vote_bytes = 0;   // the vote's own state (per-Gaussian slots, tile sums, render state;
                                //   on CUDA the device copies of the field's geometry too)
};

class FieldVote {
 public:
  // The field must outlive the vote and keep its size; only its geometry and opacity are read.
  FieldVote(const sdk::GaussianField& field, const VoteOptions& options);

  // Adds one view: `labels` is the view's consistent id image at the camera's resolution.
  // Throws ccgs::InputError naming the view when the sizes differ.
  void AddView(const sdk::Camera& camera, const sdk::LabelImage& labels, const std::string& view_name = "");

  // Adds the 3D evidence of the segmented point cloud P^s (its labelled points; with
  // count_unmasked its unlabelled ones too): each Gaussian's nearest points within the radius, by
  // label (VoteOptions::w_3d, neighbours_3d, radius_3d). Call at most once, before Finish.
  void AddPointCloud(const sdk::SegmentedPointCloud& cloud);

  // Writes each Gaussian's label, identity encoding (its object's code; a share-weighted mix of
  // codes for an ambiguous or weak one; zero when unseen) and the classifier into *field (the
  // field given to the constructor or a copy of it), and returns the counts. A Gaussian no view
  // sees stays unlabelled whatever its P^s neighbours say.
  VoteSummary Finish(sdk::GaussianField* field);

  // The best id of Gaussian i so far and its share of the total weight (kNoObject, 0 when unseen).
  sdk::label_t Best(std::int64_t i, double* share = nullptr, double* total = nullptr) const;

  core::Device device() const { return device_; }

 private:
  static constexpr int kSlots = 4;  // ids kept per Gaussian; weight of further ids goes to other_

  // Gaussian i's ids with their shares, the views' and P^s's combined (VoteOptions::w_3d), into
  // `labels` / `shares` (room for 2 * kSlots); returns how many, and the views' total weight.
  int Shares(std::int64_t i, sdk::label_t* labels, double* shares, double* total) const;

  // Brings the host copies of the slots up to date after CUDA votes.
  void SyncSlots() const;

  const sdk::GaussianField& field_;
  VoteOptions options_;
  core::Device device_;
  std::int64_t n_ = 0;
  int views_ = 0;
  double seconds_ = 0, forward_seconds_ = 0, weight_seconds_ = 0, merge_seconds_ = 0;
  std::int64_t tile_entries_ = 0;
  std::size_t scratch_bytes_ = 0;
  // Host slots (the CPU vote's own; on CUDA a copy, refreshed by SyncSlots when stale).
  mutable std::vector<sdk::label_t> slot_label_;  // [N, kSlots], kFreeClassSlot = free
  mutable std::vector<float> slot_weight_;        // [N, kSlots]
  mutable std::vector<float> other_;              // [N] weight of ids that found no free slot
  mutable bool host_stale_ = false;
  // P^s's ids near each Gaussian and their shares of its neighbours ([N, kSlots]; empty: none given).
  std::vector<sdk::label_t> cloud_label_;
  std::vector<float> cloud_share_;
  std::int64_t cloud_points_ = 0, cloud_supported_ = 0;
  double cloud_radius_ = 0;
  std::vector<std::int32_t> pixel_class_;
  render::ForwardState state_;
  core::StageTimes forward_split_;
  // On CUDA: the slots, the id image and the geometry the forward passes read.
  render::DeviceArray<sdk::label_t> device_label_;
  render::DeviceArray<float> device_weight_, device_other_;
  render::DeviceArray<std::int32_t> device_class_;
  render::DeviceArray<float> means_, log_scales_, rotations_, opacity_logits_, sh_;
};

// `count` identity codes of length `dim`: orthonormal for the first min(count, dim), unit vectors
// from a seeded generator beyond (deterministic for a seed).
std::vector<float> IdentityCodes(int count, int dim, std::uint64_t seed);

}  // namespace ccgs::lift
