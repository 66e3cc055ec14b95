// The org.ccgs.optimizer.lift stage: reads an existing 3DGS field (any 3DGS PLY, SH degree 0..3,
// with or without label and identity columns) and gives every Gaussian an object id and identity
// encoding from the consistent masks by the closed-form vote of field_vote.h, leaving geometry
// and colour as they are; optionally (`refine: true`) followed by a short identity-only
// optimisation with L_2d and L_3d (identity_refine.h), geometry and colour still unchanged.
#pragma once

#include <string>

#include "ccgs/sdk/gaussian_optimizer.h"
#include "ccgs/sdk/options.h"
#include "plugins/optimizer_lift/field_vote.h"

namespace ccgs::lift {

// The vote's options and the field to read.
struct LiftOptions : VoteOptions {
  std::string field;  // the 3DGS PLY to segment (required; the scene config's `field:` fills it)
  // After the vote, refine the identities and classifier on the device of `device` (L_2d + L_3d,
  // geometry and colour frozen); the labels become the classifier's argmax.
  bool refine = false;
  std::int64_t refine_iterations = 300;  // one training view each
  // Throws std::invalid_argument naming the option.
  void Check() const;
};

const sdk::OptionSchema<LiftOptions>& LiftSchema();

// Reads options.field, votes over the training views and masks of `input` (then, with
// options.refine, refines the result) and fills *field and *summary. Throws ccgs::InputError
// naming the field file when it is not a 3DGS PLY, or when no camera sees any of its Gaussians.
void RunLift(const LiftOptions& options, const sdk::OptimizationInput& input, const sdk::ProgressCallback& progress,
             sdk::GaussianField* field, sdk::StageSummary* summary);

}  // namespace ccgs::lift
