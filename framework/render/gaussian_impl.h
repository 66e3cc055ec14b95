// The per-Gaussian steps of the rasteriser, one body for every back end: projection (covariance,
// EWA footprint, opacity, SH colour) before binning, and the chain from the blend's per-Gaussian
// gradient sums back to the parameters after it. The CPU back end calls them from
// core::ParallelFor, the CUDA back end from one thread per Gaussian.
#pragma once

#include <cstdint>

#include "framework/render/math_impl.h"
#include "framework/render/projection_impl.h"
#include "framework/render/rasterize_impl.h"
#include "framework/render/rasterizer.h"
#include "framework/render/sh_impl.h"

namespace ccgs::render {

// Blended channels per Gaussian: colour (3), depth (1), then the D features.
inline constexpr int kDepthChannel = 3;
inline constexpr int kFeatureOffset = 4;
inline constexpr int kMaxChannels = kFeatureOffset + kMaxFeatureDim;

// Per-Gaussian results of the projection (the state's arrays, as raw pointers).
template <typename T>
struct ProjectionBuffers {
  T* means2d;                   // [N, 2]
  T* conics;                    // [N, 3]
  T* depths;                    // [N]
  std::int32_t* radii;          // [N]
  T* opacities;                 // [N]
  T* colors;                    // [N, 3]
  std::int32_t* tiles_touched;  // [N]
};

// Per-Gaussian sums of the blend backward over all pixels, one row of BlendSumStride(C) values per
// Gaussian: the projected mean (2), the conic (3), the opacity w.r.t. sigmoid(logit) (1), then the
// C channel values (colour, depth, features). One row per Gaussian keeps a Gaussian's sums
// together: the CUDA back end adds a whole row with one warp-wide atomic instruction.
inline constexpr int kSumMean2d = 0;
inline constexpr int kSumConic = 2;
inline constexpr int kSumOpacity = 5;
inline constexpr int kSumValues = 6;
CCGS_INLINE constexpr int BlendSumStride(int channels) { return kSumValues + channels; }

template <typename T>
struct BlendGradientSums {
  const T* rows;  // [N, BlendSumStride(channels)]
  int channels;   // C
};

template <typename T>
CCGS_INLINE void ProjectOne(std::int64_t i, const CameraView<T>& cam, const GaussianParamsT<T>& g, T low_pass,
                            int tiles_x, int tiles_y, const ProjectionBuffers<T>& out) {
  const Vec3<T> mean = Load3(g.means + 3 * i);
  const Vec3<T> log_scale = Load3(g.log_scales + 3 * i);
  const T* q = g.quats + 4 * i;
  const Mat3<T> cov = Covariance3d(log_scale, Vec4<T>{q[0], q[1], q[2], q[3]});
  Projected<T> p;
  if (!ProjectGaussian(cam, mean, cov, low_pass, tiles_x, tiles_y, kTileSize, &p)) {
    out.radii[i] = 0;
    out.tiles_touched[i] = 0;
    out.means2d[2 * i] = out.means2d[2 * i + 1] = T(0);
    out.depths[i] = T(0);
    return;
  }
  out.means2d[2 * i] = p.mean2d.x;
  out.means2d[2 * i + 1] = p.mean2d.y;
  out.conics[3 * i] = p.conic.a;
  out.conics[3 * i + 1] = p.conic.b;
  out.conics[3 * i + 2] = p.conic.c;
  out.depths[i] = p.depth;
  out.radii[i] = p.radius;
  out.tiles_touched[i] = (p.tile_max_x - p.tile_min_x) * (p.tile_max_y - p.tile_min_y);
  out.opacities[i] = Sigmoid(g.opacity_logits[i]);
  ShColor(g.sh_degree, g.sh + i * g.sh_coefficients * 3, mean - cam.position, out.colors + 3 * i);
}

// Writes every requested gradient of Gaussian i (zeros for one that was not drawn).
template <typename T>
CCGS_INLINE void BackwardOne(std::int64_t i, const CameraView<T>& cam, const GaussianParamsT<T>& g, T low_pass,
                             const std::int32_t* radii, const T* opacities, const BlendGradientSums<T>& sums,
                             const GaussianGradientsT<T>& out) {
  const int K = g.sh_coefficients;
  const int D = g.feature_dim;
  if (radii[i] == 0) {
    if (out.v_means)
      for (int k = 0; k < 3; ++k) out.v_means[3 * i + k] = T(0);
    if (out.v_log_scales)
      for (int k = 0; k < 3; ++k) out.v_log_scales[3 * i + k] = T(0);
    if (out.v_quats)
      for (int k = 0; k < 4; ++k) out.v_quats[4 * i + k] = T(0);
    if (out.v_opacity_logits) out.v_opacity_logits[i] = T(0);
    if (out.v_sh)
      for (int k = 0; k < K * 3; ++k) out.v_sh[i * K * 3 + k] = T(0);
    if (out.v_features)
      for (int d = 0; d < D; ++d) out.v_features[i * D + d] = T(0);
    if (out.v_means2d) out.v_means2d[2 * i] = out.v_means2d[2 * i + 1] = T(0);
    return;
  }
  const T* sg = sums.rows + i * BlendSumStride(sums.channels);
  const T* sv = sg + kSumValues;
  const Vec3<T> mean = Load3(g.means + 3 * i);
  const Vec3<T> log_scale = Load3(g.log_scales + 3 * i);
  const T* q = g.quats + 4 * i;
  const Vec4<T> quat{q[0], q[1], q[2], q[3]};
  const Mat3<T> cov = Covariance3d(log_scale, quat);
  Vec3<T> v_mean{T(0), T(0), T(0)};
  T v_coefs[48];
  ShColorBackward(g.sh_degree, g.sh + i * K * 3, mean - cam.position, sv, v_coefs, &v_mean);
  if (out.v_sh) {
    const int active = (g.sh_degree + 1) * (g.sh_degree + 1) * 3;
    for (int k = 0; k < K * 3; ++k) out.v_sh[i * K * 3 + k] = k < active ? v_coefs[k] : T(0);
  }
  const Vec2<T> v_mean2d{sg[kSumMean2d], sg[kSumMean2d + 1]};
  const Sym2<T> v_conic{sg[kSumConic], sg[kSumConic + 1], sg[kSumConic + 2]};
  Mat3<T> v_cov;
  ProjectGaussianBackward(cam, mean, cov, low_pass, v_mean2d, v_conic, sv[kDepthChannel], &v_mean, &v_cov);
  Vec3<T> v_log_scale;
  Vec4<T> v_quat;
  Covariance3dBackward(log_scale, quat, v_cov, &v_log_scale, &v_quat);
  if (out.v_means) Store3(out.v_means + 3 * i, v_mean);
  if (out.v_log_scales) Store3(out.v_log_scales + 3 * i, v_log_scale);
  if (out.v_quats) {
    out.v_quats[4 * i] = v_quat.w;
    out.v_quats[4 * i + 1] = v_quat.x;
    out.v_quats[4 * i + 2] = v_quat.y;
    out.v_quats[4 * i + 3] = v_quat.z;
  }
  if (out.v_opacity_logits) {
    const T op = opacities[i];
    out.v_opacity_logits[i] = sg[kSumOpacity] * op * (T(1) - op);
  }
  if (out.v_features)
    for (int d = 0; d < D; ++d) out.v_features[i * D + d] = sv[kFeatureOffset + d];
  if (out.v_means2d) {
    out.v_means2d[2 * i] = v_mean2d.x;
    out.v_means2d[2 * i + 1] = v_mean2d.y;
  }
}

// The kernel view of a RenderCamera.
template <typename T>
inline CameraView<T> ToCameraView(const RenderCamera& camera) {
  CameraView<T> v;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) v.R.m[r][c] = T(camera.world_to_camera[r * 4 + c]);
  v.t = {T(camera.world_to_camera[3]), T(camera.world_to_camera[7]), T(camera.world_to_camera[11])};
  v.position = {T(camera.position[0]), T(camera.position[1]), T(camera.position[2])};
  v.fx = T(camera.fx);
  v.fy = T(camera.fy);
  v.cx = T(camera.cx);
  v.cy = T(camera.cy);
  v.width = camera.width;
  v.height = camera.height;
  v.near_plane = T(camera.near_plane);
  v.far_plane = T(camera.far_plane);
  return v;
}

}  // namespace ccgs::render
