// The differentiable tile-based 3D Gaussian splatting rasteriser, forward and backward.
//
// One algorithm for every back end (CPU threaded over tiles, CUDA): project each Gaussian (EWA
// with a 2D low-pass), bin into 16x16 tiles, sort each tile's list by camera depth, then per pixel
// alpha-blend the tile's list front to back with early termination. Colour comes from spherical
// harmonics (degree 0..3, view-dependent, 3DGS clamp max(0, sh + 0.5)); an N-channel feature
// vector per Gaussian (the identity encoding), depth and accumulated alpha are blended in the same
// pass. The per-element maths lives in *_impl.h (CCGS_HOST_DEVICE) and is shared by the back ends.
//
// Every pointer is raw, in the memory of the device that runs the call (host memory for the CPU
// back end, device memory for CUDA), with its shape in a comment: `// [N, 3]` is N rows of 3
// contiguous values. Images are row-major, channels innermost: pixel (x, y) channel c of a
// [H, W, C] image is at (y * W + x) * C + c. Pixel centres are at integer coordinates (as in
// sdk::Camera).
//
// Typical use (one camera per call):
//   render::ForwardState state;
//   render::Forward(device, camera, gaussians, options, outputs, &state);
//   ... compute the loss and its gradient w.r.t. the outputs ...
//   render::Backward(gaussians, state, output_gradients, gradients);
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "ccgs/sdk/types.h"
#include "framework/core/device.h"
#include "framework/core/timer.h"
#include "framework/render/device_array.h"

namespace ccgs::render {

inline constexpr int kTileSize = 16;  // tile edge in pixels
inline constexpr int kMaxShDegree = 3;
inline constexpr int kMaxFeatureDim = 64;  // longest per-Gaussian feature vector blended

// A pinhole camera as the rasteriser uses it (OpenCV axes: x right, y down, z forward).
struct RenderCamera {
  int width = 0;
  int height = 0;
  float fx = 0, fy = 0, cx = 0, cy = 0;
  float near_plane = 0.01f;  // Gaussians whose centre has camera z below this are not drawn
  float far_plane = 1e10f;   // ... nor those beyond this
  // World-to-camera rigid transform, row-major 3x4 [R | t]: x_cam = R x_world + t.
  std::array<float, 12> world_to_camera = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
  // Camera centre in world coordinates (the origin of SH view directions): -R^T t.
  std::array<float, 3> position = {0, 0, 0};

  // From an SDK camera (row-major camera-to-world); inverts the pose in double precision.
  static RenderCamera FromSdk(const sdk::Camera& camera, float near_plane = 0.01f,
                              float far_plane = 1e10f);
  int tiles_x() const { return (width + kTileSize - 1) / kTileSize; }
  int tiles_y() const { return (height + kTileSize - 1) / kTileSize; }
  // Throws naming the bad field (size, focal length, planes, non-rigid rotation).
  void Check() const;
};

// The Gaussians to render: a non-owning view of structure-of-arrays parameters, in the same
// conventions as sdk::GaussianField. T is float for the public back ends (double exists for the
// CPU back end only, for tight finite-difference tests).
template <typename T>
struct GaussianParamsT {
  std::int64_t count = 0;             // N
  const T* means = nullptr;           // [N, 3] world positions
  const T* log_scales = nullptr;      // [N, 3] log of the standard deviations along the axes
  const T* quats = nullptr;           // [N, 4] rotation, w x y z, any non-zero norm
  const T* opacity_logits = nullptr;  // [N] opacity = sigmoid(logit)
  // [N, K, 3]: per Gaussian K = sh_coefficients SH coefficients, coefficient-major, RGB innermost.
  const T* sh = nullptr;
  int sh_coefficients = 1;  // K, the stored stride per Gaussian: >= (sh_degree + 1)^2, <= 16
  int sh_degree = 0;        // active degree 0..3 (higher stored coefficients are ignored)
  const T* features = nullptr;  // [N, D] per-Gaussian feature vector; null when D = 0
  int feature_dim = 0;          // D, 0 .. kMaxFeatureDim

  // Throws naming the bad field (missing pointer, degree too high for the stride, ...).
  void Check() const;
};
using GaussianParams = GaussianParamsT<float>;

// A view of an SDK field's buffers (the field must outlive the view); sh_degree defaults to the
// field's own degree, or pass a lower active degree.
GaussianParams ViewOf(const sdk::GaussianField& field, int active_sh_degree = -1);

struct RenderOptions {
  // Colour behind everything (features and depth get 0 there).
  std::array<float, 3> background = {0, 0, 0};
  // Variance in px^2 added to the diagonal of every 2D covariance (EWA low-pass, 3DGS uses 0.3).
  float low_pass = 0.3f;
  // false: Forward projects and sorts the tile lists only, writing no image (the outputs must all
  // be null), leaving final_transmittance and last_contributor unset and keeping no gathered
  // tile lists (the CPU back end's largest buffers); what AddBlendWeights needs, at a fraction of
  // the time and memory. Backward refuses such a state.
  bool blend = true;
  // Throws naming the bad field.
  void Check() const;
};

// Where Forward writes its images; caller-allocated, in the memory of the device. Any may be null
// (not wanted); the saved state is computed regardless.
template <typename T>
struct RenderOutputsT {
  T* color = nullptr;     // [H, W, 3] sum_i w_i c_i + T_final * background
  T* features = nullptr;  // [H, W, D] sum_i w_i f_i
  // [H, W] sum_i w_i z_i: alpha-weighted camera z (divide by alpha for the expected depth).
  T* depth = nullptr;
  T* alpha = nullptr;  // [H, W] 1 - T_final
};
using RenderOutputs = RenderOutputsT<float>;

// Gradients of the loss w.r.t. Forward's outputs, same shapes; null means zero.
template <typename T>
struct OutputGradientsT {
  const T* v_color = nullptr;     // [H, W, 3]
  const T* v_features = nullptr;  // [H, W, D]
  const T* v_depth = nullptr;     // [H, W]
  const T* v_alpha = nullptr;     // [H, W]
};
using OutputGradients = OutputGradientsT<float>;

// Where Backward writes the gradients w.r.t. the Gaussian parameters (overwritten, not added to);
// caller-allocated, in the memory of the device. A null pointer skips that group.
template <typename T>
struct GaussianGradientsT {
  T* v_means = nullptr;           // [N, 3]
  T* v_log_scales = nullptr;      // [N, 3]
  T* v_quats = nullptr;           // [N, 4] (w.r.t. the unnormalised quaternion given)
  T* v_opacity_logits = nullptr;  // [N]
  T* v_sh = nullptr;              // [N, K, 3] (coefficients above the active degree get 0)
  T* v_features = nullptr;        // [N, D]
  // [N, 2] gradient w.r.t. the projected 2D mean in pixels, the densification signal. Use
  // ScreenGradientNorm (rasterize_impl.h) for 3DGS's NDC-scaled norm that its 2e-4 threshold
  // is meant for.
  T* v_means2d = nullptr;
};
using GaussianGradients = GaussianGradientsT<float>;

// Scratch a back end keeps between calls (the CUDA sort buffers and gradient sums), opaque here.
struct RenderWorkspace;

// What Forward saves for Backward (and what densification reads: radii, means2d), in the memory
// of `device`. Reuse one state across iterations: its arrays only grow.
template <typename T>
struct ForwardStateT {
  core::Device device;
  RenderCamera camera;
  RenderOptions options;
  std::int64_t count = 0;  // N at the time of Forward
  int sh_degree = 0;
  int sh_coefficients = 1;
  int feature_dim = 0;

  // Per Gaussian.
  DeviceArray<T> means2d;             // [N, 2] projected centre, pixels
  DeviceArray<T> conics;              // [N, 3] inverse 2D covariance (a, b, c) = [[a, b], [b, c]]
  DeviceArray<T> depths;              // [N] camera z of the centre
  DeviceArray<std::int32_t> radii;    // [N] 3-sigma screen radius in px, 0 = not drawn
  DeviceArray<T> opacities;           // [N] sigmoid(logit)
  DeviceArray<T> colors;              // [N, 3] clamped SH colour for this view
  DeviceArray<std::int32_t> tiles_touched;  // [N] number of tiles the Gaussian overlaps

  // Tile binning: the Gaussians of tile t are sorted_ids[tile_ranges[2t] .. tile_ranges[2t+1]),
  // front to back (ties by Gaussian index).
  std::int64_t intersection_count = 0;  // M
  DeviceArray<std::int32_t> tile_ranges;  // [tiles_y * tiles_x, 2]
  DeviceArray<std::int32_t> sorted_ids;   // [M]

  // Per pixel.
  DeviceArray<T> final_transmittance;           // [H, W] T after the last contributor
  DeviceArray<std::int32_t> last_contributor;   // [H, W] entries of the tile list processed

  // Back-end scratch reused across calls so that steady-state iterations do not allocate.
  std::shared_ptr<RenderWorkspace> workspace;
  // When set, the CUDA back end waits for each stage and adds its time here (project, sort,
  // blend_forward, backward); null = no synchronisation.
  core::StageTimes* profile = nullptr;

  // Bytes held by the state's arrays (not counting the workspace).
  std::size_t bytes() const;
};
using ForwardState = ForwardStateT<float>;

// Renders `gaussians` seen by `camera` on `device` (CPU, or CUDA when compiled in). Fills the
// non-null outputs and *state. Throws on bad input, naming the field.
void Forward(core::Device device, const RenderCamera& camera, const GaussianParams& gaussians,
             const RenderOptions& options, const RenderOutputs& outputs, ForwardState* state);

// Gradients of the loss w.r.t. the Gaussian parameters, given its gradients w.r.t. the outputs of
// the Forward call that filled `state` (with the same `gaussians`). Runs on state.device.
void Backward(const GaussianParams& gaussians, const ForwardState& state,
              const OutputGradients& output_gradients, const GaussianGradients& gradients);

// One Gaussian's blend weights summed over the pixels of one class (SumBlendWeights).
struct ClassWeight {
  std::int32_t gaussian = 0;  // index into the rendered Gaussians
  std::int32_t pixel_class = 0;
  float weight = 0;  // sum over the class's pixels of alpha * T, as Forward blended it
};

// The blend weights of the Forward that filled `state`, summed per Gaussian and pixel class:
// pixel_class [H, W] gives each pixel a class >= 0, or -1 for a pixel that counts for nothing.
// Each pixel walks its list front to back exactly as Forward did (same skip and stop rules), so
// the weights of a pixel sum to its alpha. (*per_tile)[t] receives tile t's sums, one entry per
// (Gaussian, class) pair with a positive weight, Gaussians in tile-list order; the vectors are
// reused between calls. CPU states only (AddBlendWeights is the form for both back ends).
void SumBlendWeights(const ForwardState& state, const std::int32_t* pixel_class,
                     std::vector<std::vector<ClassWeight>>* per_tile);

// A vote's per-Gaussian class slots (class_slots_impl.h), in the memory of the state's device:
// each Gaussian keeps its first `slots` classes with their summed weights, later classes add to
// its `other` sum.
struct ClassSlots {
  std::int32_t* label = nullptr;  // [N, slots] class, or kFreeClassSlot (-1); start all free
  float* weight = nullptr;        // [N, slots]
  float* other = nullptr;         // [N]
  int slots = 0;
};

// What one AddBlendWeights call took.
struct BlendWeightCost {
  double sum_seconds = 0;    // walking the tile lists (the CPU's per-tile sums, the CUDA kernel)
  double merge_seconds = 0;  // adding the CPU's per-tile sums into the slots (0 on CUDA)
  std::size_t scratch_bytes = 0;  // the per-tile sums the CPU keeps in the state's workspace
};

// Adds the blend weights of the Forward that filled `state`, summed per Gaussian and pixel class
// as SumBlendWeights sums them, into `slots`; pixel_class [H, W] is in the state's device memory.
// The CPU back end sums per tile and merges in tile order, each thread owning a range of
// Gaussians: the result does not depend on the thread count. The CUDA back end adds each pixel's
// weights atomically: equal to the CPU's up to float rounding, except that for a Gaussian with
// more classes than slots, which classes got a slot depends on arrival order.
BlendWeightCost AddBlendWeights(const ForwardState& state, const std::int32_t* pixel_class, const ClassSlots& slots);

}  // namespace ccgs::render
