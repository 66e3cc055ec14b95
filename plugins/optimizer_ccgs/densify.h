// Adaptive density control as in 3DGS with the CCGS rules: Gaussians whose mean view-space
// gradient exceeds a threshold are cloned (small) or split in two (large); clones and split
// children inherit their parent's class and local plane, and split children are projected onto
// the parent's plane (x' = x - d n). Pruning by opacity and size; periodic opacity reset.
#pragma once

#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "plugins/optimizer_ccgs/gaussian_state.h"

namespace ccgs::optim {

struct DensifyOptions {
  double grad_threshold = 2e-4;  // on the mean NDC-scaled view-space gradient norm
  double percent_dense = 0.01;   // clone when max scale <= percent_dense * extent, else split
  double extent = 1.0;           // scene extent (scene units)
  bool split_projection = true;
  double min_opacity = 0.005;
  bool prune_large = false;      // also prune by screen radius / world scale (after the first reset)
  double max_screen_radius = 20;
  double max_world_scale = 0.1;  // * extent
  std::int64_t max_gaussians = 1 << 30;  // no clone/split beyond this count (largest gradients first)
};

struct DensifyResult {
  std::int64_t cloned = 0;
  std::int64_t split = 0;  // parents split (each replaced by two children)
  std::int64_t pruned = 0;
};

// What one densification step does, as data: the rows of the densified state and where each comes
// from, so that a back end can move the rows of every array in its own memory.
struct DensifyPlan {
  std::vector<std::int64_t> sources;  // [N'] row of the current state each new row copies
  std::vector<std::uint8_t> added;    // [N'] 1 = a clone or split child (moments, statistics start at 0)
  std::vector<std::int64_t> child_rows;   // [C] new rows that are split children
  std::vector<float> child_means;         // [C, 3] their sampled (and projected) centres
  std::vector<float> child_log_scales;    // [C, 3] their shrunk scales
  DensifyResult result;
};

// Plans a step from the statistics, scales, rotations, opacities, centres and planes of `state`
// (no other array is read).
DensifyPlan PlanDensify(const GaussianState& state, const DensifyOptions& options, std::mt19937_64* rng);
// Carries the plan out on the host arrays (every array of VisitArrays; statistics reset). With
// `carry`, only the arrays it accepts (by VisitArrays name) are carried; the others are only resized
// (for a back end that moves them in its own memory).
void ApplyDensifyPlan(const DensifyPlan& plan, GaussianState* state,
                      const std::function<bool(const char* name)>& carry = nullptr);
// One densification step on `state`: PlanDensify then ApplyDensifyPlan.
DensifyResult Densify(GaussianState* state, const DensifyOptions& options, std::mt19937_64* rng);

// Sets every opacity to at most `max_opacity` and clears the opacity moments.
void ResetOpacity(GaussianState* state, float max_opacity = 0.01f);

}  // namespace ccgs::optim
