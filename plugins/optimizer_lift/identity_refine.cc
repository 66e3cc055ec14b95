#include "plugins/optimizer_lift/identity_refine.h"

#include <algorithm>

#include "framework/core/check.h"
#include "framework/core/timer.h"
#include "plugins/optimizer_ccgs/trainer.h"

namespace ccgs::lift {

RefineSummary RefineIdentities(const RefineOptions& options, const sdk::OptimizationInput& input,
                               const std::vector<bool>& seen, const sdk::ProgressCallback& progress,
                               sdk::GaussianField* field) {
  core::Timer timer;
  CCGS_CHECK(seen.size() == field->size(),
             "RefineIdentities: " << seen.size() << " seen flags for " << field->size() << " Gaussians");
  optim::OptimizerOptions trainer_options;
  trainer_options.train_geometry = false;
  trainer_options.iterations = options.iterations;
  trainer_options.device = options.device;
  trainer_options.seed = options.seed;
  trainer_options.identity_dim = field->identity_dim;
  trainer_options.sh_degree = field->sh_degree;
  trainer_options.l2d_ignore_unlabelled = !options.train_unmasked;
  trainer_options.progress_interval = options.progress_interval;
  const sdk::OptimizationInput views{input.frames, input.masks, nullptr};
  optim::Trainer trainer(trainer_options, views, *field);

  RefineSummary summary;
  summary.device = trainer.device().ToString();
  const int pass = std::min<int>(options.iterations, static_cast<int>(input.frames.size()));
  int first_count = 0, last_count = 0;
  const auto add_losses = [&](const optim::Trainer& t) {
    const int done = t.iteration();
    const bool first = done <= pass, last = done > options.iterations - pass;
    if (!first && !last) return;  // reading the losses waits for the device
    const optim::IterationLosses& l = t.losses();
    if (first) summary.l2d_start += l.l2d, summary.l3d_start += l.l3d, ++first_count;
    if (last) summary.l2d_end += l.l2d, summary.l3d_end += l.l3d, ++last_count;
  };
  summary.stopped = !optim::StepWithProgress(trainer, options.iterations, options.progress_interval, "refine",
                                             progress, add_losses);
  summary.iterations = trainer.iteration();
  for (double* start : {&summary.l2d_start, &summary.l3d_start}) *start /= std::max(1, first_count);
  for (double* end : {&summary.l2d_end, &summary.l3d_end}) *end /= std::max(1, last_count);

  sdk::GaussianField refined = trainer.Field();
  for (std::size_t i = 0; i < refined.size(); ++i) {
    if (!seen[i]) refined.labels[i] = sdk::kNoObject;
    summary.changed += refined.labels[i] != field->labels[i] ? 1 : 0;
  }
  *field = std::move(refined);
  summary.seconds = timer.Seconds();
  return summary;
}

}  // namespace ccgs::lift
