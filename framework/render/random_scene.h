// Random Gaussian scenes in front of a camera, for the rasteriser's tests and benchmark (not part
// of the library): positions spread through the view frustum, log-scales giving footprints of a
// few pixels, random rotations, opacities, SH coefficients and features.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "ccgs/sdk/types.h"
#include "framework/render/rasterizer.h"

namespace ccgs::render {

template <typename T>
struct SceneBuffers {
  std::int64_t count = 0;
  int sh_coefficients = 1;
  int sh_degree = 0;
  int feature_dim = 0;
  std::vector<T> means, log_scales, quats, opacity_logits, sh, features;

  GaussianParamsT<T> View() const {
    GaussianParamsT<T> v;
    v.count = count;
    v.means = means.data();
    v.log_scales = log_scales.data();
    v.quats = quats.data();
    v.opacity_logits = opacity_logits.data();
    v.sh = sh.data();
    v.sh_coefficients = sh_coefficients;
    v.sh_degree = sh_degree;
    v.features = feature_dim > 0 ? features.data() : nullptr;
    v.feature_dim = feature_dim;
    return v;
  }
  // The scene as an SDK field without labels or identity (float scenes; every Gaussian
  // unlabelled), for the benchmarks and tests that take a field.
  sdk::GaussianField ToField() const {
    sdk::GaussianField f;
    f.sh_degree = sh_degree;
    f.identity_dim = 0;
    f.means.assign(means.begin(), means.end());
    f.log_scales.assign(log_scales.begin(), log_scales.end());
    f.rotations.assign(quats.begin(), quats.end());
    f.opacity_logits.assign(opacity_logits.begin(), opacity_logits.end());
    f.sh.assign(sh.begin(), sh.end());
    f.labels.assign(static_cast<std::size_t>(count), sdk::kNoObject);
    return f;
  }
  void Resize(std::int64_t n) {
    count = n;
    means.resize(n * 3);
    log_scales.resize(n * 3);
    quats.resize(n * 4);
    opacity_logits.resize(n);
    sh.resize(n * sh_coefficients * 3);
    features.resize(n * feature_dim);
  }
  template <typename U>
  SceneBuffers<U> Cast() const {
    SceneBuffers<U> out;
    out.count = count;
    out.sh_coefficients = sh_coefficients;
    out.sh_degree = sh_degree;
    out.feature_dim = feature_dim;
    out.means.assign(means.begin(), means.end());
    out.log_scales.assign(log_scales.begin(), log_scales.end());
    out.quats.assign(quats.begin(), quats.end());
    out.opacity_logits.assign(opacity_logits.begin(), opacity_logits.end());
    out.sh.assign(sh.begin(), sh.end());
    out.features.assign(features.begin(), features.end());
    return out;
  }
};

// A camera at `eye` looking at `target` (OpenCV axes; world -y is up). `target` must not lie
// straight above or below `eye`.
inline sdk::Camera LookAtCamera(int width, int height, double focal, const double eye[3], const double target[3]) {
  sdk::Camera cam;
  cam.width = width;
  cam.height = height;
  cam.fx = cam.fy = focal;
  cam.cx = 0.5 * (width - 1);
  cam.cy = 0.5 * (height - 1);
  double z[3] = {target[0] - eye[0], target[1] - eye[1], target[2] - eye[2]};
  double n = std::sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2]);
  for (double& v : z) v /= n;
  const double up[3] = {0, -1, 0};
  double x[3] = {z[1] * up[2] - z[2] * up[1], z[2] * up[0] - z[0] * up[2], z[0] * up[1] - z[1] * up[0]};
  // x = z cross up (right), y = z cross x (down): a right-handed OpenCV frame.
  n = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
  for (double& v : x) v /= n;
  const double y[3] = {z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]};
  for (int r = 0; r < 3; ++r) {
    cam.cam_to_world[r * 4 + 0] = x[r];
    cam.cam_to_world[r * 4 + 1] = y[r];
    cam.cam_to_world[r * 4 + 2] = z[r];
    cam.cam_to_world[r * 4 + 3] = eye[r];
  }
  return cam;
}

// n random Gaussians inside the frustum of `camera` between depths near and far, with screen
// footprints of about `pixel_sigma` pixels (log-normal spread).
template <typename T>
SceneBuffers<T> RandomScene(const RenderCamera& camera, std::int64_t n, int sh_degree, int feature_dim,
                            std::uint32_t seed, double near_depth = 1.0, double far_depth = 6.0,
                            double pixel_sigma = 3.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  SceneBuffers<T> s;
  s.sh_degree = sh_degree;
  s.sh_coefficients = (sh_degree + 1) * (sh_degree + 1);
  s.feature_dim = feature_dim;
  s.Resize(n);
  const auto& m = camera.world_to_camera;
  for (std::int64_t i = 0; i < n; ++i) {
    const double z = near_depth + (far_depth - near_depth) * uni(rng);
    const double u = uni(rng) * camera.width, v = uni(rng) * camera.height;
    const double pc[3] = {(u - camera.cx) / camera.fx * z, (v - camera.cy) / camera.fy * z, z};
    // world = R^T (pc - t)
    for (int r = 0; r < 3; ++r) {
      double w = 0;
      for (int k = 0; k < 3; ++k) w += m[k * 4 + r] * (pc[k] - m[k * 4 + 3]);
      s.means[3 * i + r] = T(w);
    }
    const double world_sigma = pixel_sigma * z / camera.fx;
    for (int a = 0; a < 3; ++a) s.log_scales[3 * i + a] = T(std::log(world_sigma) + 0.5 * normal(rng));
    double q[4], qn = 0;
    for (double& c : q) {
      c = normal(rng);
      qn += c * c;
    }
    for (int c = 0; c < 4; ++c) s.quats[4 * i + c] = T(q[c] / std::sqrt(qn));
    s.opacity_logits[i] = T(normal(rng));
    for (int k = 0; k < s.sh_coefficients * 3; ++k) s.sh[i * s.sh_coefficients * 3 + k] = T((k < 3 ? 1.0 : 0.3) * normal(rng));
    for (int d = 0; d < feature_dim; ++d) s.features[i * feature_dim + d] = T(normal(rng));
  }
  return s;
}

}  // namespace ccgs::render
