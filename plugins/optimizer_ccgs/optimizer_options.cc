#include "plugins/optimizer_ccgs/optimizer_options.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "framework/core/check.h"

namespace ccgs::optim {

const sdk::OptionSchema<OptimizerOptions>& OptimizerSchema() {
  using O = OptimizerOptions;
  using sdk::Above;
  using sdk::AtLeast;
  using sdk::Int;
  using sdk::Number;
  constexpr std::int64_t kCount = 1'000'000'000;  // iterations, intervals and counts: well inside int
  static const sdk::OptionSchema<O> schema{
      Int("iterations", &O::iterations, 1, 10'000'000, "training iterations (one view each); schedules scale with it"),
      sdk::Text("device", &O::device, "cpu | cuda | cuda:N | auto"),
      Int("seed", &O::seed, 0, std::numeric_limits<std::int64_t>::max(),
          "random seed (view order, split samples, identity initialisation)"),
      Number("lambda_dssim", &O::lambda_dssim, sdk::Fraction(), "L_img = (1-lambda) L1 + lambda D-SSIM"),
      Number("w_plane", &O::w_plane, AtLeast(0), "weight of L_plane"),
      Number("w_2d", &O::w_2d, AtLeast(0), "weight of L_2d (rendered identity vs consistent masks)"),
      Number("w_3d", &O::w_3d, AtLeast(0), "weight of L_3d (per-Gaussian identity vs P^s label)"),
      Number("depth_weight", &O::depth_weight, AtLeast(0),
             "weight of the depth loss: L1 of the rendered expected depth against the frame's depth, over the "
             "pixels with depth (0 = off)"),
      sdk::Flag("plane_regularization", &O::plane_regularization, "use L_plane"),
      sdk::Flag("split_projection", &O::split_projection, "project split Gaussians onto the parent's local plane"),
      sdk::Flag("l2d_ignore_unlabelled", &O::l2d_ignore_unlabelled,
                "leave pixels without a mask out of L_2d (false: a background class)"),
      sdk::Flag("train_geometry", &O::train_geometry,
                "false: geometry and colour stay as they start; only identity and classifier train (L_2d, L_3d)"),
      Int("identity_dim", &O::identity_dim, 1, 64, "length of the identity encoding"),
      Int("plane_knn", &O::plane_knn, 3, 64, "same-class neighbours per plane fit"),
      Int("l3d_samples", &O::l3d_samples, 0, kCount, "Gaussians sampled per iteration for L_3d (0 = all)"),
      Number("lr_position_init", &O::lr_position_init, Above(0), "position rate at the start (x scene extent)"),
      Number("lr_position_final", &O::lr_position_final, Above(0), "position rate at the end (exponential decay)"),
      Number("lr_sh_dc", &O::lr_sh_dc, AtLeast(0), "SH DC rate (8x 3DGS, for short runs)"),
      Number("lr_sh_rest", &O::lr_sh_rest, AtLeast(0), "higher SH bands' rate (8x 3DGS)"),
      Number("lr_opacity", &O::lr_opacity, AtLeast(0), "opacity rate (3DGS)"),
      Number("lr_scaling", &O::lr_scaling, AtLeast(0), "scale rate (2x 3DGS, for short runs)"),
      Number("lr_rotation", &O::lr_rotation, AtLeast(0), "rotation rate (3DGS)"),
      Number("lr_identity", &O::lr_identity, AtLeast(0), "identity encoding rate"),
      Number("lr_classifier", &O::lr_classifier, AtLeast(0), "classifier rate"),
      Int("sh_degree", &O::sh_degree, 0, 3, "final SH degree"),
      Int("reference_iterations", &O::reference_iterations, 1, kCount,
          "run length the schedules below are stated for"),
      Int("sh_increase_interval", &O::sh_increase_interval, 1, kCount,
          "SH degree + 1 every this many (scaled, at least 50)"),
      Int("plane_refit_interval", &O::plane_refit_interval, 1, kCount, "plane refit interval (scaled, at least 50)"),
      Int("densify_from", &O::densify_from, 0, kCount, "first densifying iteration (scaled)"),
      Int("densify_until", &O::densify_until, 0, kCount, "last densifying iteration (scaled)"),
      Int("densification_interval", &O::densification_interval, 1, kCount,
          "densify every this many (scaled, at least 10)"),
      Int("opacity_reset_interval", &O::opacity_reset_interval, 1, kCount,
          "opacity reset interval (scaled, at least 500)"),
      Number("densify_grad_threshold", &O::densify_grad_threshold, Above(0),
             "NDC view-space gradient norm that densifies (3DGS)"),
      Number("percent_dense", &O::percent_dense, Above(0), "clone at max scale <= this x extent, else split"),
      Number("min_opacity", &O::min_opacity, sdk::Range{0, 1, false, true}, "prune below this opacity"),
      Number("max_screen_radius", &O::max_screen_radius, Above(0), "prune above this many pixels"),
      Number("max_world_scale", &O::max_world_scale, Above(0), "prune above this x extent"),
      Int("max_gaussians", &O::max_gaussians, 1, kCount, "no growth beyond this count"),
      Number("max_growth", &O::max_growth, AtLeast(1), "no growth beyond this multiple of the initial count"),
      Int("max_initial_gaussians", &O::max_initial_gaussians, 1, kCount, "P^s is subsampled spatially (voxel grid) to at most this many points"),
      Number("background", &O::background, sdk::Fraction(), "grey level behind the scene"),
      Int("progress_interval", &O::progress_interval, 1, kCount, "iterations between progress events")};
  return schema;
}

void OptimizerOptions::Check() const {
  try {
    OptimizerSchema().Check(*this);
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());
  }
  CCGS_CHECK_INPUT(densify_until >= densify_from,
                   "optimizer options 'densify_from' (" << densify_from << ") and 'densify_until' ("
                                                        << densify_until << ") must satisfy from <= until");
  CCGS_CHECK_INPUT(train_geometry || w_2d > 0 || w_3d > 0,
                   "optimizer option 'train_geometry' is false (identity only) but 'w_2d' and 'w_3d' are both 0: "
                   "nothing would train");
}

int OptimizerOptions::Scaled(int reference_value, int floor) const {
  const double scaled = static_cast<double>(reference_value) * iterations / reference_iterations;
  return std::max(floor, static_cast<int>(std::lround(scaled)));
}

}  // namespace ccgs::optim
