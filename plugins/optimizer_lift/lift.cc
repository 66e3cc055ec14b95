#include "plugins/optimizer_lift/lift.h"

#include <cstdio>
#include <sstream>

#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/core/timer.h"
#include "framework/scene/field_ply.h"
#include "plugins/optimizer_lift/identity_refine.h"

namespace ccgs::lift {

const sdk::OptionSchema<LiftOptions>& LiftSchema() {
  using O = LiftOptions;
  using V = VoteOptions;
  static const sdk::OptionSchema<O> schema{
      sdk::Text("field", &O::field, "the 3DGS PLY to segment (Inria 3DGS, gsplat, nerfstudio ns-export, ccgs)")
          .Required(),
      sdk::Number("min_share", &V::min_share, sdk::Between(0, 1),
                  "a Gaussian takes its best id when at least this share of its blend weight lands on it"),
      sdk::Number("min_weight", &V::min_weight, sdk::AtLeast(0),
                  "... and its blend weight over all views (pixels' worth of alpha * T) is at least this"),
      sdk::Number("w_3d", &V::w_3d, sdk::AtLeast(0),
                  "weight of the segmented point cloud P^s's labels (each Gaussian's nearest points) against "
                  "the views' blend-weight shares; 0: the views alone"),
      sdk::Int("neighbours_3d", &V::neighbours_3d, 1, kMaxNeighbours3d,
               "P^s neighbours a Gaussian consults (its nearest within radius_3d)"),
      sdk::Number("radius_3d", &V::radius_3d, sdk::Above(0),
                  "... within this many times the cloud's point spacing"),
      sdk::Flag("count_unmasked", &V::count_unmasked,
                "pixels no mask covers vote for 'no object' (false: they do not vote)"),
      sdk::Int("identity_dim", &V::identity_dim, 1, 64, "length of the identity encoding written per Gaussian"),
      sdk::Int("seed", &V::seed, 0, std::int64_t(1) << 62,
               "seed of the identity codes beyond the first identity_dim (orthonormal) ones"),
      sdk::Text("device", &V::device,
                "where the vote (and the refinement) runs: cpu | cuda | cuda:N | auto (a GPU when there is one)"),
      sdk::Flag("refine", &O::refine,
                "after the vote, a short identity-only optimisation (L_2d + L_3d against the vote's labels, "
                "geometry and colour frozen); labels = the classifier's argmax"),
      sdk::Int("refine_iterations", &O::refine_iterations, 1, 100000,
               "iterations of the refinement (one training view each)")};
  return schema;
}

void LiftOptions::Check() const {
  LiftSchema().Check(*this);
  if (field.empty()) throw std::invalid_argument("option 'field' is empty");
  VoteOptions::Check();
}

void RunLift(const LiftOptions& options, const sdk::OptimizationInput& input, const sdk::ProgressCallback& progress,
             sdk::GaussianField* field, sdk::StageSummary* summary) {
  core::Timer timer;
  CCGS_CHECK_INPUT(input.masks.size() == input.frames.size(),
                   "lift: " << input.masks.size() << " mask sets for " << input.frames.size() << " frames");
  *field = scene::ReadFieldPly(options.field);
  CCGS_CHECK_INPUT(field->size() > 0, options.field << ": the field has no Gaussians");
  const double read_seconds = timer.Seconds();
  FieldVote vote(*field, options);
  bool stopped = false;
  for (std::size_t i = 0; i < input.frames.size(); ++i) {
    vote.AddView(input.frames[i].camera, input.masks[i].labels, input.frames[i].name);
    if (!sdk::ReportProgress(progress, {"lift", static_cast<std::int64_t>(i + 1),
                                        static_cast<std::int64_t>(input.frames.size()), {}})) {
      stopped = true;
      break;
    }
  }
  if (!stopped && input.cloud && options.w_3d > 0) vote.AddPointCloud(*input.cloud);
  const VoteSummary v = vote.Finish(field);
  CCGS_CHECK_INPUT(v.seen > 0, options.field << ": none of its " << v.gaussians << " Gaussians is seen by any of the "
                                             << v.views
                                             << " training cameras (all behind or outside every view): the field and "
                                                "the dataset's poses are not in the same frame");
  if (v.seen * 10 < v.gaussians) {
    CCGS_WARN(options.field << ": only " << v.seen << " of " << v.gaussians
                            << " Gaussians are seen by the training cameras; the rest stay unlabelled");
  }
  CCGS_CHECK_INPUT(v.labelled > 0, options.field << ": no Gaussian took an object id (" << v.seen << " seen, "
                                                 << v.ambiguous << " ambiguous, " << v.weak << " weak, " << v.background
                                                 << " on unmasked pixels): are the masks empty?");
  RefineSummary r;
  if (options.refine && !stopped) {
    std::vector<bool> seen(field->size());
    for (std::size_t i = 0; i < seen.size(); ++i) {
      double total = 0;
      vote.Best(static_cast<std::int64_t>(i), nullptr, &total);
      seen[i] = total > 0;
    }
    RefineOptions refine;
    refine.iterations = static_cast<int>(options.refine_iterations);
    refine.device = options.device;
    refine.seed = static_cast<std::uint64_t>(options.seed);
    refine.train_unmasked = options.count_unmasked;
    r = RefineIdentities(refine, input, seen, progress, field);
    stopped = r.stopped;
  }
  const double seconds = timer.Seconds();
  summary->stopped_early = stopped;
  summary->figures = {{"gaussians", double(v.gaussians)},
                      {"views", double(v.views)},
                      {"seen", double(v.seen)},
                      {"labelled", double(v.labelled)},
                      {"ambiguous", double(v.ambiguous)},
                      {"weak", double(v.weak)},
                      {"background", double(v.background)},
                      {"unseen", double(v.unseen)},
                      {"cloud_points", double(v.cloud_points)},
                      {"cloud_supported", double(v.cloud_supported)},
                      {"cloud_radius", v.cloud_radius},
                      {"classes", double(v.classes)},
                      {"seconds", seconds},
                      {"read_seconds", read_seconds},
                      {"vote_seconds", v.seconds},
                      {"seconds_per_view", v.views > 0 ? v.seconds / v.views : 0},
                      {"vote_bytes", double(v.vote_bytes)},
                      {"peak_memory_bytes", double(core::PeakMemoryBytes())}};
  if (options.refine) {
    summary->figures.insert(summary->figures.end(), {{"refine_iterations", double(r.iterations)},
                                                     {"refine_seconds", r.seconds},
                                                     {"refine_changed", double(r.changed)},
                                                     {"refine_loss_l2d_start", r.l2d_start},
                                                     {"refine_loss_l2d", r.l2d_end},
                                                     {"refine_loss_l3d_start", r.l3d_start},
                                                     {"refine_loss_l3d", r.l3d_end}});
  }
  char brief[256];
  std::snprintf(brief, sizeof brief,
                "%lld Gaussians over %d views in %.1f s on %s: %lld labelled (%d ids), %lld ambiguous, %lld weak, %lld on "
                "unmasked pixels, %lld unseen%s",
                static_cast<long long>(v.gaussians), v.views, seconds, v.device.c_str(), static_cast<long long>(v.labelled),
                v.classes,
                static_cast<long long>(v.ambiguous), static_cast<long long>(v.weak),
                static_cast<long long>(v.background), static_cast<long long>(v.unseen),
                stopped ? " (stopped early)" : "");
  summary->brief = brief;
  if (v.cloud_points > 0) {
    std::snprintf(brief, sizeof brief, "; P^s weighed in at w_3d %g: %lld Gaussians within %.3g of its %lld labelled points",
                  options.w_3d, static_cast<long long>(v.cloud_supported), v.cloud_radius,
                  static_cast<long long>(v.cloud_points));
    summary->brief += brief;
  }
  if (options.refine && r.iterations > 0) {
    std::snprintf(brief, sizeof brief,
                  "; refined over %d iterations in %.1f s on %s: %lld labels changed, L_2d %.3f -> %.3f, L_3d %.3f -> "
                  "%.3f",
                  r.iterations, r.seconds, r.device.c_str(), static_cast<long long>(r.changed), r.l2d_start, r.l2d_end,
                  r.l3d_start, r.l3d_end);
    summary->brief += brief;
  }
}

}  // namespace ccgs::lift
