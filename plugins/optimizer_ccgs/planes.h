// The piecewise-plane constraint: a local plane per Gaussian, fitted through its k
// nearest Gaussians of the same class (refitted every few iterations and held fixed in between),
// and L_plane = mean |distance of each centre to its plane| with its gradient w.r.t. the centres.
// The per-element maths (plane fit, distance, projection) is render/plane_impl.h; the fit runs on
// the CPU (the CUDA trainer overlaps it with training), the loss on either back end (training_ops.h).
#pragma once

#include <cstdint>
#include <vector>

namespace ccgs::optim {

struct LocalPlanes {
  std::vector<float> points;          // [N, 3] point on each Gaussian's plane
  std::vector<float> normals;         // [N, 3] unit normal
  std::vector<std::uint8_t> valid;    // [N] 0 = no plane (class too small, unlabelled, degenerate)
  std::size_t size() const { return valid.size(); }
  std::int64_t valid_count() const;  // Gaussians with a plane
};

// Fits every Gaussian's plane through its k nearest neighbours (itself included) among the Gaussians
// with the same class index. Gaussians whose class is negative or equals skip_class get no plane.
LocalPlanes FitLocalPlanes(const float* means /* [N, 3] */, std::int64_t count,
                           const std::int32_t* classes /* [N] */, int k, int skip_class);

// Mean over Gaussians with a plane of |n . (x - p)|; accumulates weight * d(mean)/d(means) into
// v_means ([N, 3], may be null). Returns the unweighted mean (0 without planes).
double PlaneLoss(const float* means, std::int64_t count, const LocalPlanes& planes, double weight,
                 float* v_means);

}  // namespace ccgs::optim
