// A Gaussian segmentation field made directly from a segmented point cloud: one small isotropic
// Gaussian per point with the point's colour and label. Useful for previews and exports before
// any optimisation, and as a test field with known contents.
#pragma once

#include "ccgs/sdk/types.h"

namespace ccgs::scene {

struct FieldFromPointCloudOptions {
  float scale = 0.01f;    // standard deviation of each Gaussian (field units), > 0
  float opacity = 0.9f;   // in (0, 1)
  int sh_degree = 0;      // 0..3; higher coefficients are zero
  int identity_dim = 16;  // >= 0; each label gets a fixed unit identity vector (0 = none)
  void Check() const;     // throws ccgs::InputError naming the bad field
};

// Also fills the identity classifier so that each label's identity is classified as that label.
sdk::GaussianField FieldFromPointCloud(const sdk::SegmentedPointCloud& cloud, const FieldFromPointCloudOptions& options);
sdk::GaussianField FieldFromPointCloud(const sdk::SegmentedPointCloud& cloud, float scale);

// A field with known, varied contents for tests and benchmarks: `objects` Gaussian blobs of points
// (ids 1..objects) plus unlabelled points (every `unlabelled_every`-th, 0 = none), random
// anisotropic scales, rotations, opacities and SH coefficients of `sh_degree`. Deterministic in seed.
struct RandomFieldOptions {
  std::size_t gaussians = 1000;
  int objects = 5;
  int unlabelled_every = 10;
  int sh_degree = 3;
  int identity_dim = 16;
  unsigned seed = 1;
};
sdk::GaussianField RandomField(const RandomFieldOptions& options);

// The fixed unit identity vector FieldFromPointCloud gives a label (deterministic).
std::vector<float> IdentityForLabel(sdk::label_t label, int identity_dim);

}  // namespace ccgs::scene
