// Initialisation of the Gaussian field from the segmented point cloud P^s (3DGS's recipe: one
// isotropic Gaussian per point, scale from the mean distance to its three nearest neighbours,
// opacity 0.1, colour in the SH DC term) plus CCGS's class handling: every Gaussian keeps its
// point's label, and the identity encodings and classifier start from one random unit code per class.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "ccgs/sdk/types.h"
#include "plugins/optimizer_ccgs/losses.h"

namespace ccgs::optim {

// The classes the classifier scores: every label of the masks and the cloud, ascending (kNoObject
// included when it occurs: it is the "background" class).
std::vector<sdk::label_t> CollectClasses(std::span<const sdk::MaskSet> masks, const sdk::SegmentedPointCloud& cloud);

// Index of `label` in the ascending `classes`, -1 when absent.
int ClassIndex(const std::vector<sdk::label_t>& classes, sdk::label_t label);

struct InitialField {
  sdk::GaussianField field;          // sh_degree as asked, SH rest zero, identity [N, D]
  std::vector<std::int32_t> targets; // [N] class index of each Gaussian's label
  Classifier classifier;             // [K, D]
};

// Indices of at most max_points of the points `xyz` ([N, 3]) spread over space: all of them when
// there are few enough, else the first point of each voxel of the smallest grid that keeps at most
// max_points (a cloud denser in one place keeps its sparse parts, unlike every k-th point).
std::vector<std::size_t> SpatialSubsample(std::span<const float> xyz, std::int64_t max_points);

// One Gaussian per point of `cloud` (SpatialSubsample'd to at most max_points). Throws InputError
// when the cloud is empty or inconsistent.
InitialField InitializeField(const sdk::SegmentedPointCloud& cloud, const std::vector<sdk::label_t>& classes,
                             int sh_degree, int identity_dim, std::int64_t max_points, std::uint64_t seed);

// A stand-in for P^s when the associator gives none (a 2D-only association such as video2d): the
// frames' depth back-projected on an even pixel grid (about max_points in all), coloured from the
// image and labelled from each frame's consistent mask. Throws InputError when no frame has depth.
sdk::SegmentedPointCloud CloudFromFrames(std::span<const sdk::Frame> frames, std::span<const sdk::MaskSet> masks,
                                         std::int64_t max_points);

// 3DGS's scene extent: 1.1 x the largest distance of a camera centre from their mean; falls back to
// half the cloud's bounding-box diagonal when the cameras do not spread.
double SceneExtent(std::span<const sdk::Frame> frames, const std::vector<float>& xyz);

}  // namespace ccgs::optim
