// Options of the CCGS Gaussian optimiser: loss weights, learning rates, schedules and the switches
// the ablation uses. The loss weights and schedules are the paper's (L_img = 0.8 L1 + 0.2 D-SSIM,
// total = L_img + 10 L_plane + L_2d + L_3d, the 3DGS schedule); the run length, the SH and
// scaling rates and the caps are this project's (`preset: ccgs`), and `preset: paper` sets the
// paper's values: docs/DEVIATIONS.md lists each with its measured reason. Every schedule is stated
// for a reference run of `reference_iterations` and scaled to `iterations` (see Scaled()).
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>

#include "ccgs/sdk/options.h"

namespace ccgs::optim {

struct OptimizerOptions {
  // Iterations (one training view each). On the generated room at 320x240 with the defaults below,
  // 700 reach 28.5 dB held-out PSNR (500: 28.0, too close to the 28 dB target) and keep
  // `ccgs demo` near 2 minutes on two cores; the paper uses 30000.
  int iterations = 700;
  // Where to run: cpu | cuda | auto (core::ResolveDevice).
  std::string device = "cpu";
  std::uint64_t seed = 1;

  // Loss weights.
  double lambda_dssim = 0.2;  // L_img = (1 - lambda) L1 + lambda (1 - SSIM)
  double w_plane = 10.0;
  double w_2d = 1.0;
  double w_3d = 1.0;
  // Depth loss: mean |rendered expected depth - frame depth| over the pixels with depth (0 = off,
  // as in the paper). Off by default: on the generated room (bench_optimizer --room
  // --room-depth-weight W, 700 iterations, ground-truth P^s and masks) it shows no gain beyond the
  // spread between runs. Held-out PSNR / mIoU_3D / Chamfer: without it 30.51 dB / 93.4 / 0.01336 and
  // 30.21 / 93.9 / 0.01334 (two runs; threaded sums round differently), weight 0.1 30.23 / 94.2 /
  // 0.01331, weight 0.03 29.90 / 93.4 / 0.01331.
  double depth_weight = 0.0;
  bool plane_regularization = true;  // L_plane on/off (ablation)
  bool split_projection = true;      // project split children onto the parent's plane (ablation)
  // Pixels no mask covers (kNoObject in the consistent masks) say nothing about identity: leave
  // them out of L_2d (true) or train them as a "background" class (false, Gaussian Grouping's way).
  bool l2d_ignore_unlabelled = true;

  // false: the geometry (means, scales, rotations, opacities) and colour (SH) of the start field
  // stay as they are, bit for bit: no image, plane or depth loss, no Adam step of those groups, no
  // densification, pruning, opacity reset or plane refit; only the identity encodings and the
  // classifier train, on L_2d and L_3d (the refinement of a field segmented by the lift stage).
  bool train_geometry = true;

  // Identity encoding and plane fitting.
  int identity_dim = 16;
  // Gaussians L_3d is evaluated on per iteration (a fresh random sample each time, an unbiased
  // estimate of the mean over all of them); 0 = all.
  std::int64_t l3d_samples = 16384;
  int plane_knn = 10;  // neighbours of the same class a plane is fitted through

  // Learning rates (3DGS; position rates are multiplied by the scene extent and decay
  // exponentially from init to final over the run). Identity and classifier as Gaussian Grouping.
  double lr_position_init = 1.6e-4;
  double lr_position_final = 1.6e-6;
  // SH rates are 8x the 3DGS ones (2.5e-3, 1.25e-4): a run of a few hundred iterations needs the
  // colours to converge faster (on the generated room, 500 iterations: +0.7 dB held-out PSNR).
  double lr_sh_dc = 2e-2;
  double lr_sh_rest = 2e-2 / 20;
  double lr_opacity = 0.05;
  // Scale rate 2x 3DGS: the split children must shrink to the texture detail within a few hundred
  // iterations (generated room, 500 iterations, max_growth 4, held-out PSNR: 7e-3 27.7 dB,
  // 1e-2 28.0, 2e-2 27.7).
  double lr_scaling = 1e-2;
  double lr_rotation = 1e-3;
  double lr_identity = 2.5e-3;
  double lr_classifier = 5e-4;

  int sh_degree = 3;  // final SH degree

  // Schedules at the reference run length, scaled by iterations / reference_iterations (with the
  // floors the accessors below state).
  int reference_iterations = 30000;
  int sh_increase_interval = 1000;  // SH degree + 1 every this many
  int plane_refit_interval = 1000;
  int densify_from = 500;
  int densify_until = 15000;
  int densification_interval = 100;
  int opacity_reset_interval = 3000;

  // Densification thresholds (3DGS).
  double densify_grad_threshold = 2e-4;  // NDC-scaled view-space gradient norm
  double percent_dense = 0.01;           // clone when max scale <= this * extent, else split
  double min_opacity = 0.005;            // prune below
  double max_screen_radius = 20.0;       // px, prune above (after the first opacity reset)
  double max_world_scale = 0.1;          // * extent, prune above (after the first opacity reset)
  std::int64_t max_gaussians = 150000;   // densification stops growing beyond this
  // ... or beyond this multiple of the initial count. In a short run the first densifications
  // (iterations 10-30 of 500) split nearly every Gaussian of the coarse P^s, and the sooner the
  // children exist the longer they train. Generated room, 500 iterations, lr_scaling 5e-3,
  // held-out PSNR: growth 2 26.9 dB, 3 27.2, 4 27.9 for 5% more CPU time per iteration; growing
  // gradually instead (every 50 iterations from 50 to 300) reached only 27.2 at growth 4. With
  // lr_scaling 1e-2, growth 6 gains 0.05 dB over 4 for 36% more time.
  double max_growth = 4.0;
  // P^s is subsampled spatially (one point per voxel, the voxel as small as keeps at most this
  // many) when it has more points.
  std::int64_t max_initial_gaussians = 50000;

  double background = 0;  // grey level behind the scene, the same in every channel
  int progress_interval = 10;  // iterations between progress events

  // Throws ccgs::InputError naming the first bad field (the schema's ranges, then densify_from <=
  // densify_until, then an identity-only run without an identity term).
  void Check() const;
  // An interval or iteration of the reference schedule, scaled to `iterations` and at least
  // `floor` (intervals keep a floor so that short runs do not refit or densify every iteration).
  int Scaled(int reference_value, int floor = 1) const;
  // The effective schedule of this run.
  int ShIncreaseInterval() const { return Scaled(sh_increase_interval, 50); }
  int PlaneRefitInterval() const { return Scaled(plane_refit_interval, 50); }
  int DensifyFrom() const { return Scaled(densify_from, 0); }
  int DensifyUntil() const { return Scaled(densify_until, 0); }
  int DensificationInterval() const { return Scaled(densification_interval, 10); }
  // The opacity reset keeps a floor of 500 iterations, and a reset fires only while at least
  // kOpacityRecovery iterations remain: after one, the opacities start again from 0.01 and need
  // hundreds of iterations to recover. Large Gaussians are pruned from the first reset interval on
  // (as 3DGS does). So a run shorter than about 1000 iterations has neither inside its
  // densification window (at the default 700 the window is 12..350): pruning large Gaussians that
  // early, or resetting with no time left, costs more than it saves (the test scene of
  // Trainer.ShortFitReducesLossesAndKeepsClasses at 150 iterations: pruning from iteration 37
  // leaves L1 at 3x its first value instead of below half). From 3000 iterations on the schedule
  // is 3DGS's, scaled (Schedule.* in trainer_test.cc).
  static constexpr int kOpacityRecovery = 500;
  int OpacityResetInterval() const { return Scaled(opacity_reset_interval, 500); }
  bool OpacityResetAt(int iteration) const {
    return iteration > 0 && iteration < DensifyUntil() && iteration % OpacityResetInterval() == 0 &&
           iterations - iteration >= kOpacityRecovery;
  }
};

// The plugin's option table: every field above, keyed by its name, with its range.
const sdk::OptionSchema<OptimizerOptions>& OptimizerSchema();

}  // namespace ccgs::optim
