#include "plugins/optimizer_ccgs/optimizer_options.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "framework/core/check.h"

namespace ccgs::optim {

void OptimizerOptions::Check() const {
  CCGS_CHECK_INPUT(iterations >= 1, "optimizer option 'iterations' must be >= 1, got " << iterations);
  CCGS_CHECK_INPUT(device == "cpu" || device == "auto" || device.rfind("cuda", 0) == 0,
                   "optimizer option 'device' must be cpu, cuda, cuda:N or auto, got '" << device << "'");
  CCGS_CHECK_INPUT(lambda_dssim >= 0 && lambda_dssim <= 1,
                   "optimizer option 'lambda_dssim' must be in [0, 1], got " << lambda_dssim);
  CCGS_CHECK_INPUT(w_plane >= 0, "optimizer option 'w_plane' must be >= 0, got " << w_plane);
  CCGS_CHECK_INPUT(w_2d >= 0, "optimizer option 'w_2d' must be >= 0, got " << w_2d);
  CCGS_CHECK_INPUT(w_3d >= 0, "optimizer option 'w_3d' must be >= 0, got " << w_3d);
  CCGS_CHECK_INPUT(identity_dim >= 1 && identity_dim <= 64,
                   "optimizer option 'identity_dim' must be in [1, 64], got " << identity_dim);
  CCGS_CHECK_INPUT(l3d_samples >= 0, "optimizer option 'l3d_samples' must be >= 0, got " << l3d_samples);
  CCGS_CHECK_INPUT(plane_knn >= 3 && plane_knn <= 64,
                   "optimizer option 'plane_knn' must be in [3, 64], got " << plane_knn);
  const std::pair<const char*, double> rates[] = {
      {"lr_position_init", lr_position_init}, {"lr_position_final", lr_position_final},
      {"lr_sh_dc", lr_sh_dc},                 {"lr_sh_rest", lr_sh_rest},
      {"lr_opacity", lr_opacity},             {"lr_scaling", lr_scaling},
      {"lr_rotation", lr_rotation},           {"lr_identity", lr_identity},
      {"lr_classifier", lr_classifier}};
  for (const auto& [name, value] : rates) {
    CCGS_CHECK_INPUT(std::isfinite(value) && value >= 0,
                     "optimizer option '" << name << "' must be a finite rate >= 0, got " << value);
  }
  CCGS_CHECK_INPUT(lr_position_init > 0 && lr_position_final > 0,
                   "optimizer options 'lr_position_init' and 'lr_position_final' must be > 0 (exponential decay)");
  CCGS_CHECK_INPUT(sh_degree >= 0 && sh_degree <= 3, "optimizer option 'sh_degree' must be in [0, 3], got " << sh_degree);
  CCGS_CHECK_INPUT(reference_iterations >= 1,
                   "optimizer option 'reference_iterations' must be >= 1, got " << reference_iterations);
  const std::pair<const char*, int> intervals[] = {{"sh_increase_interval", sh_increase_interval},
                                                   {"plane_refit_interval", plane_refit_interval},
                                                   {"densification_interval", densification_interval},
                                                   {"opacity_reset_interval", opacity_reset_interval},
                                                   {"progress_interval", progress_interval}};
  for (const auto& [name, value] : intervals) {
    CCGS_CHECK_INPUT(value >= 1, "optimizer option '" << name << "' must be >= 1, got " << value);
  }
  CCGS_CHECK_INPUT(densify_from >= 0 && densify_until >= densify_from,
                   "optimizer options 'densify_from' (" << densify_from << ") and 'densify_until' ("
                                                        << densify_until << ") must satisfy 0 <= from <= until");
  CCGS_CHECK_INPUT(densify_grad_threshold > 0,
                   "optimizer option 'densify_grad_threshold' must be > 0, got " << densify_grad_threshold);
  CCGS_CHECK_INPUT(percent_dense > 0, "optimizer option 'percent_dense' must be > 0, got " << percent_dense);
  CCGS_CHECK_INPUT(min_opacity >= 0 && min_opacity < 1,
                   "optimizer option 'min_opacity' must be in [0, 1), got " << min_opacity);
  CCGS_CHECK_INPUT(max_screen_radius > 0, "optimizer option 'max_screen_radius' must be > 0, got " << max_screen_radius);
  CCGS_CHECK_INPUT(max_world_scale > 0, "optimizer option 'max_world_scale' must be > 0, got " << max_world_scale);
  CCGS_CHECK_INPUT(max_gaussians >= 1, "optimizer option 'max_gaussians' must be >= 1, got " << max_gaussians);
  CCGS_CHECK_INPUT(max_growth >= 1, "optimizer option 'max_growth' must be >= 1, got " << max_growth);
  CCGS_CHECK_INPUT(max_initial_gaussians >= 1,
                   "optimizer option 'max_initial_gaussians' must be >= 1, got " << max_initial_gaussians);
  for (float c : background) {
    CCGS_CHECK_INPUT(c >= 0 && c <= 1, "optimizer option 'background' components must be in [0, 1], got " << c);
  }
}

int OptimizerOptions::Scaled(int reference_value, int floor) const {
  const double scaled = static_cast<double>(reference_value) * iterations / reference_iterations;
  return std::max(floor, static_cast<int>(std::lround(scaled)));
}

OptimizerOptions ReadOptimizerOptions(sdk::PluginOptions& o) {
  OptimizerOptions r;
  auto get_int = [&](const char* key, int fallback) { return static_cast<int>(o.GetInt(key, fallback)); };
  r.iterations = get_int("iterations", r.iterations);
  r.device = o.GetString("device", r.device);
  r.seed = static_cast<std::uint64_t>(o.GetInt("seed", static_cast<std::int64_t>(r.seed)));
  r.lambda_dssim = o.GetDouble("lambda_dssim", r.lambda_dssim);
  r.w_plane = o.GetDouble("w_plane", r.w_plane);
  r.w_2d = o.GetDouble("w_2d", r.w_2d);
  r.w_3d = o.GetDouble("w_3d", r.w_3d);
  r.plane_regularization = o.GetBool("plane_regularization", r.plane_regularization);
  r.split_projection = o.GetBool("split_projection", r.split_projection);
  r.l2d_ignore_unlabelled = o.GetBool("l2d_ignore_unlabelled", r.l2d_ignore_unlabelled);
  r.identity_dim = get_int("identity_dim", r.identity_dim);
  r.plane_knn = get_int("plane_knn", r.plane_knn);
  r.l3d_samples = o.GetInt("l3d_samples", r.l3d_samples);
  r.lr_position_init = o.GetDouble("lr_position_init", r.lr_position_init);
  r.lr_position_final = o.GetDouble("lr_position_final", r.lr_position_final);
  r.lr_sh_dc = o.GetDouble("lr_sh_dc", r.lr_sh_dc);
  r.lr_sh_rest = o.GetDouble("lr_sh_rest", r.lr_sh_rest);
  r.lr_opacity = o.GetDouble("lr_opacity", r.lr_opacity);
  r.lr_scaling = o.GetDouble("lr_scaling", r.lr_scaling);
  r.lr_rotation = o.GetDouble("lr_rotation", r.lr_rotation);
  r.lr_identity = o.GetDouble("lr_identity", r.lr_identity);
  r.lr_classifier = o.GetDouble("lr_classifier", r.lr_classifier);
  r.sh_degree = get_int("sh_degree", r.sh_degree);
  r.reference_iterations = get_int("reference_iterations", r.reference_iterations);
  r.sh_increase_interval = get_int("sh_increase_interval", r.sh_increase_interval);
  r.plane_refit_interval = get_int("plane_refit_interval", r.plane_refit_interval);
  r.densify_from = get_int("densify_from", r.densify_from);
  r.densify_until = get_int("densify_until", r.densify_until);
  r.densification_interval = get_int("densification_interval", r.densification_interval);
  r.opacity_reset_interval = get_int("opacity_reset_interval", r.opacity_reset_interval);
  r.densify_grad_threshold = o.GetDouble("densify_grad_threshold", r.densify_grad_threshold);
  r.percent_dense = o.GetDouble("percent_dense", r.percent_dense);
  r.min_opacity = o.GetDouble("min_opacity", r.min_opacity);
  r.max_screen_radius = o.GetDouble("max_screen_radius", r.max_screen_radius);
  r.max_world_scale = o.GetDouble("max_world_scale", r.max_world_scale);
  r.max_gaussians = o.GetInt("max_gaussians", r.max_gaussians);
  r.max_growth = o.GetDouble("max_growth", r.max_growth);
  r.max_initial_gaussians = o.GetInt("max_initial_gaussians", r.max_initial_gaussians);
  const double bg = o.GetDouble("background", r.background[0]);
  r.background = {static_cast<float>(bg), static_cast<float>(bg), static_cast<float>(bg)};
  r.progress_interval = get_int("progress_interval", r.progress_interval);
  r.Check();
  return r;
}

const char* const kOptimizerOptionsHelp =
    "iterations=700: training iterations (one view each); schedules scale with it\n"
    "device=cpu: cpu | cuda | auto\n"
    "seed=1: random seed (view order, split samples, identity initialisation)\n"
    "lambda_dssim=0.2: L_img = (1-lambda) L1 + lambda D-SSIM\n"
    "w_plane=10: weight of L_plane\n"
    "w_2d=1: weight of L_2d (rendered identity vs consistent masks)\n"
    "w_3d=1: weight of L_3d (per-Gaussian identity vs P^s label)\n"
    "plane_regularization=true: use L_plane\n"
    "split_projection=true: project split Gaussians onto the parent's local plane\n"
    "l2d_ignore_unlabelled=true: leave pixels without a mask out of L_2d (false: a background class)\n"
    "identity_dim=16: length of the identity encoding\n"
    "plane_knn=10: same-class neighbours per plane fit\n"
    "l3d_samples=16384: Gaussians sampled per iteration for L_3d (0 = all)\n"
    "lr_position_init=1.6e-4, lr_position_final=1.6e-6: position rate (x scene extent), exponential decay\n"
    "lr_sh_dc=2e-2, lr_sh_rest=1e-3: SH rates (8x 3DGS, for short runs)\n"
    "lr_opacity=0.05, lr_rotation=1e-3: 3DGS rates; lr_scaling=1e-2: 2x 3DGS, for short runs\n"
    "lr_identity=2.5e-3, lr_classifier=5e-4: identity encoding and classifier rates\n"
    "sh_degree=3: final SH degree\n"
    "reference_iterations=30000: run length the schedules below are stated for\n"
    "sh_increase_interval=1000, plane_refit_interval=1000, densify_from=500, densify_until=15000,\n"
    "  densification_interval=100, opacity_reset_interval=3000: schedules, scaled to iterations with floors\n"
    "  (SH and plane refit >= 50, densification >= 10, opacity reset >= 500 iterations or half the\n"
    "  densification window when that is shorter)\n"
    "densify_grad_threshold=2e-4, percent_dense=0.01, min_opacity=0.005, max_screen_radius=20,\n"
    "  max_world_scale=0.1: 3DGS densification thresholds\n"
    "max_gaussians=150000, max_growth=4: no growth beyond this count or this multiple of the initial count\n"
    "max_initial_gaussians=50000: P^s is subsampled spatially (voxel grid) to at most this many points\n"
    "background=0: grey level behind the scene\n"
    "progress_interval=10: iterations between progress events\n";

}  // namespace ccgs::optim
