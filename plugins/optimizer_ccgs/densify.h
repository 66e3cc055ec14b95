// Adaptive density control as in 3DGS with the CCGS rules: Gaussians whose mean view-space
// gradient exceeds a threshold are cloned (small) or split in two (large); clones and split
// children inherit their parent's class and local plane, and split children are projected onto
// the parent's plane (x' = x - d n). Pruning by opacity and size; periodic opacity reset.
#pragma once

#include <cstdint>
#include <random>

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

// One densification step on `state` (statistics reset afterwards).
DensifyResult Densify(GaussianState* state, const DensifyOptions& options, std::mt19937_64* rng);

// Sets every opacity to at most `max_opacity` and clears the opacity moments.
void ResetOpacity(GaussianState* state, float max_opacity = 0.01f);

}  // namespace ccgs::optim
