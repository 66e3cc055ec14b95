// Similarity alignment for the 3D metrics: a reconstruction (DUSt3R pointmaps, COLMAP poses) lives
// in its own frame, scale and orientation, and mIoU_3D and Chamfer mean something only once it is
// brought into the ground truth's. Umeyama's closed-form least-squares similarity on matched points
// (for `ccgs eval field --align`: the reconstruction's camera centres against the dataset's).
#pragma once

#include <array>
#include <span>

namespace ccgs::eval {

// x -> scale * R x + t.
struct Similarity {
  double scale = 1;
  std::array<double, 9> rotation = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major
  std::array<double, 3> translation = {0, 0, 0};

  std::array<double, 3> Apply(const std::array<double, 3>& x) const;
  // Transforms [N, 3] points in place.
  void ApplyInPlace(std::span<float> xyz) const;
};

struct SimilarityFit {
  Similarity transform;
  int pairs = 0;
  double rms = 0;  // root mean square distance of the transformed source points from the targets
};

// The similarity taking `source` onto `target` ([N, 3] each, the same N) in the least-squares
// sense (Umeyama 1991). Throws ccgs::InputError naming what is wrong when there are fewer than 3
// pairs, the sizes differ, a value is not finite or the source points are (nearly) collinear.
SimilarityFit FitSimilarity(std::span<const double> source, std::span<const double> target);

}  // namespace ccgs::eval
