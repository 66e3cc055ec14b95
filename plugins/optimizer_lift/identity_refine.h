// The optional refinement of a voted field (the lift stage's `refine: true`): a short identity-only
// run of the CCGS trainer started from the vote's field, with the paper's L_2d (the rendered
// identity, classified, against the consistent masks) and L_3d (each Gaussian's identity against
// its label, the vote's labels standing in for P^s). Geometry and colour are frozen
// (OptimizerOptions::train_geometry false): the field keeps them bit for bit; only the identity
// encodings and the classifier move, and the labels become the classifier's argmax.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "ccgs/sdk/gaussian_optimizer.h"

namespace ccgs::lift {

struct RefineOptions {
  int iterations = 300;        // one training view each
  std::string device = "cpu";  // cpu | cuda | cuda:N | auto
  std::uint64_t seed = 1;      // view order and L_3d samples
  // Pixels no mask covers train a "no object" class (the vote's count_unmasked); otherwise they
  // are left out of L_2d.
  bool train_unmasked = false;
  int progress_interval = 10;  // iterations between "refine" progress events
};

struct RefineSummary {
  int iterations = 0;          // run (fewer than asked when progress stopped it)
  bool stopped = false;
  double seconds = 0;
  std::string device;          // where it ran
  std::int64_t changed = 0;    // Gaussians whose label the refinement changed
  // The terms' means over the first and the last pass over the training views (one view per
  // iteration; a pass is min(views, iterations) iterations).
  double l2d_start = 0, l2d_end = 0;
  double l3d_start = 0, l3d_end = 0;
};

// Refines *field (the vote's output: identity, classifier, labels) over the training views and
// masks of `input`. A Gaussian with seen[i] false (no view saw it) stays unlabelled, with the zero
// identity the vote gave it. Throws ccgs::InputError when the field has no identity or classifier.
RefineSummary RefineIdentities(const RefineOptions& options, const sdk::OptimizationInput& input,
                               const std::vector<bool>& seen, const sdk::ProgressCallback& progress,
                               sdk::GaussianField* field);

}  // namespace ccgs::lift
