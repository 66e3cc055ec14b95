#include "framework/render/rasterizer.h"

#include <cmath>

#include "framework/core/check.h"
#include "framework/render/rasterizer_cpu.h"
#if defined(CCGS_RENDER_CUDA)
#include "framework/render/rasterizer_cuda.h"
#endif

namespace ccgs::render {

RenderCamera RenderCamera::FromSdk(const sdk::Camera& camera, float near_plane, float far_plane) {
  RenderCamera out;
  out.width = camera.width;
  out.height = camera.height;
  out.fx = static_cast<float>(camera.fx);
  out.fy = static_cast<float>(camera.fy);
  out.cx = static_cast<float>(camera.cx);
  out.cy = static_cast<float>(camera.cy);
  out.near_plane = near_plane;
  out.far_plane = far_plane;
  const auto& m = camera.cam_to_world;  // [R_cw | c] row-major
  // World-to-camera: R = R_cw^T, t = -R_cw^T c.
  for (int r = 0; r < 3; ++r) {
    double t = 0;
    for (int c = 0; c < 3; ++c) {
      out.world_to_camera[r * 4 + c] = static_cast<float>(m[c * 4 + r]);
      t -= m[c * 4 + r] * m[c * 4 + 3];
    }
    out.world_to_camera[r * 4 + 3] = static_cast<float>(t);
    out.position[r] = static_cast<float>(m[r * 4 + 3]);
  }
  return out;
}

void RenderCamera::Check() const {
  CCGS_CHECK_INPUT(width > 0 && height > 0, "RenderCamera: image size " << width << "x" << height
                                                                        << " must be positive");
  CCGS_CHECK_INPUT(std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0,
                   "RenderCamera: focal lengths fx=" << fx << " fy=" << fy << " must be positive");
  CCGS_CHECK_INPUT(std::isfinite(cx) && std::isfinite(cy),
                   "RenderCamera: principal point cx=" << cx << " cy=" << cy << " must be finite");
  CCGS_CHECK_INPUT(near_plane > 0 && far_plane > near_plane,
                   "RenderCamera: need 0 < near_plane < far_plane, got near_plane="
                       << near_plane << " far_plane=" << far_plane);
  // The rotation block must be orthonormal (a rigid transform).
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double dot = 0;
      for (int k = 0; k < 3; ++k) dot += double(world_to_camera[i * 4 + k]) * world_to_camera[j * 4 + k];
      CCGS_CHECK_INPUT(std::abs(dot - (i == j ? 1.0 : 0.0)) < 1e-3,
                       "RenderCamera: world_to_camera rotation is not orthonormal (rows "
                           << i << "," << j << " give " << dot << ")");
    }
}

template <typename T>
void GaussianParamsT<T>::Check() const {
  CCGS_CHECK_INPUT(count >= 0 && count < (std::int64_t(1) << 31),
                   "GaussianParams: count " << count << " out of range");
  CCGS_CHECK_INPUT(sh_degree >= 0 && sh_degree <= kMaxShDegree,
                   "GaussianParams: sh_degree " << sh_degree << " not in 0.." << kMaxShDegree);
  CCGS_CHECK_INPUT(sh_coefficients >= (sh_degree + 1) * (sh_degree + 1) && sh_coefficients <= 16,
                   "GaussianParams: sh_coefficients " << sh_coefficients << " must be in "
                                                      << (sh_degree + 1) * (sh_degree + 1)
                                                      << "..16 for sh_degree " << sh_degree);
  CCGS_CHECK_INPUT(feature_dim >= 0 && feature_dim <= kMaxFeatureDim,
                   "GaussianParams: feature_dim " << feature_dim << " not in 0.." << kMaxFeatureDim);
  if (count == 0) return;
  CCGS_CHECK_INPUT(means, "GaussianParams: means is null");
  CCGS_CHECK_INPUT(log_scales, "GaussianParams: log_scales is null");
  CCGS_CHECK_INPUT(quats, "GaussianParams: quats is null");
  CCGS_CHECK_INPUT(opacity_logits, "GaussianParams: opacity_logits is null");
  CCGS_CHECK_INPUT(sh, "GaussianParams: sh is null");
  CCGS_CHECK_INPUT(feature_dim == 0 || features, "GaussianParams: features is null with feature_dim "
                                                     << feature_dim);
}

template struct GaussianParamsT<float>;
template struct GaussianParamsT<double>;

GaussianParams ViewOf(const sdk::GaussianField& field, int active_sh_degree) {
  const std::size_t n = field.size();
  const int k = field.sh_coefficients();
  CCGS_CHECK_INPUT(field.means.size() == n * 3 && field.log_scales.size() == n * 3 &&
                       field.rotations.size() == n * 4 && field.sh.size() == n * k * 3 &&
                       (field.identity.empty() || field.identity.size() == n * field.identity_dim),
                   "GaussianField: buffer sizes disagree with " << n << " Gaussians (means "
                       << field.means.size() << ", log_scales " << field.log_scales.size() << ", rotations "
                       << field.rotations.size() << ", sh " << field.sh.size() << " for " << k
                       << " coefficients x 3, identity " << field.identity.size() << ")");
  GaussianParams view;
  view.count = static_cast<std::int64_t>(n);
  view.means = field.means.data();
  view.log_scales = field.log_scales.data();
  view.quats = field.rotations.data();
  view.opacity_logits = field.opacity_logits.data();
  view.sh = field.sh.data();
  view.sh_coefficients = k;
  view.sh_degree = active_sh_degree < 0 ? field.sh_degree : std::min(active_sh_degree, field.sh_degree);
  if (!field.identity.empty()) {
    view.features = field.identity.data();
    view.feature_dim = field.identity_dim;
  }
  return view;
}

void RenderOptions::Check() const {
  for (int c = 0; c < 3; ++c)
    CCGS_CHECK_INPUT(std::isfinite(background[c]), "RenderOptions: background[" << c << "] is not finite");
  CCGS_CHECK_INPUT(low_pass >= 0 && std::isfinite(low_pass),
                   "RenderOptions: low_pass " << low_pass << " must be >= 0");
}

template <typename T>
std::size_t ForwardStateT<T>::bytes() const {
  return means2d.bytes() + conics.bytes() + depths.bytes() + radii.bytes() + opacities.bytes() +
         colors.bytes() + tiles_touched.bytes() + tile_ranges.bytes() + sorted_ids.bytes() +
         final_transmittance.bytes() + last_contributor.bytes();
}
template struct ForwardStateT<float>;
template struct ForwardStateT<double>;

template <typename T>
void CheckForwardInputs(const RenderCamera& camera, const GaussianParamsT<T>& gaussians,
                        const RenderOptions& options) {
  camera.Check();
  gaussians.Check();
  options.Check();
}
template void CheckForwardInputs(const RenderCamera&, const GaussianParamsT<float>&, const RenderOptions&);
template void CheckForwardInputs(const RenderCamera&, const GaussianParamsT<double>&, const RenderOptions&);

template <typename T>
void CheckBackwardInputs(const GaussianParamsT<T>& gaussians, const ForwardStateT<T>& state) {
  gaussians.Check();
  CCGS_CHECK(state.options.blend, "render::Backward: the state's Forward did not blend (RenderOptions::blend false)");
  CCGS_CHECK(gaussians.count == state.count && gaussians.sh_degree == state.sh_degree &&
                 gaussians.sh_coefficients == state.sh_coefficients &&
                 gaussians.feature_dim == state.feature_dim,
             "render::Backward: the Gaussians (count " << gaussians.count << ", sh_degree "
                 << gaussians.sh_degree << ", feature_dim " << gaussians.feature_dim
                 << ") are not those of the Forward call that filled the state (count " << state.count
                 << ", sh_degree " << state.sh_degree << ", feature_dim " << state.feature_dim << ")");
}
template void CheckBackwardInputs(const GaussianParamsT<float>&, const ForwardStateT<float>&);
template void CheckBackwardInputs(const GaussianParamsT<double>&, const ForwardStateT<double>&);

template <typename T>
void PrepareForwardState(core::Device device, const RenderCamera& camera, const GaussianParamsT<T>& g,
                         const RenderOptions& options, ForwardStateT<T>* s) {
  s->device = device;
  for (auto* a : {&s->means2d, &s->conics, &s->depths, &s->opacities, &s->colors, &s->final_transmittance})
    a->SetDevice(device);
  for (auto* a : {&s->radii, &s->tiles_touched, &s->tile_ranges, &s->sorted_ids, &s->last_contributor})
    a->SetDevice(device);
  s->camera = camera;
  s->options = options;
  s->count = g.count;
  s->sh_degree = g.sh_degree;
  s->sh_coefficients = g.sh_coefficients;
  s->feature_dim = g.feature_dim;
  const std::size_t n = static_cast<std::size_t>(g.count);
  const std::size_t pixels = static_cast<std::size_t>(camera.width) * camera.height;
  s->means2d.Resize(n * 2);
  s->conics.Resize(n * 3);
  s->depths.Resize(n);
  s->radii.Resize(n);
  s->opacities.Resize(n);
  s->colors.Resize(n * 3);
  s->tiles_touched.Resize(n);
  s->tile_ranges.Resize(static_cast<std::size_t>(camera.tiles_x()) * camera.tiles_y() * 2);
  s->final_transmittance.Resize(pixels);
  s->last_contributor.Resize(pixels);
}
template void PrepareForwardState(core::Device, const RenderCamera&, const GaussianParamsT<float>&,
                                  const RenderOptions&, ForwardStateT<float>*);
template void PrepareForwardState(core::Device, const RenderCamera&, const GaussianParamsT<double>&,
                                  const RenderOptions&, ForwardStateT<double>*);

void Forward(core::Device device, const RenderCamera& camera, const GaussianParams& gaussians,
             const RenderOptions& options, const RenderOutputs& outputs, ForwardState* state) {
  CCGS_CHECK(state, "render::Forward: state is null");
  CheckForwardInputs(camera, gaussians, options);
  CCGS_CHECK(options.blend || (!outputs.color && !outputs.features && !outputs.depth && !outputs.alpha),
             "render::Forward: images asked for with RenderOptions::blend false");
  if (device.is_cuda()) {
#if defined(CCGS_RENDER_CUDA)
    ForwardCuda(device, camera, gaussians, options, outputs, state);
    return;
#else
    CCGS_THROW("render::Forward: device " << device.ToString() << " requested but this build has no CUDA back end");
#endif
  }
  ForwardCpu(camera, gaussians, options, outputs, state);
}

void Backward(const GaussianParams& gaussians, const ForwardState& state, const OutputGradients& output_gradients,
              const GaussianGradients& gradients) {
  CheckBackwardInputs(gaussians, state);
  if (state.device.is_cuda()) {
#if defined(CCGS_RENDER_CUDA)
    BackwardCuda(gaussians, state, output_gradients, gradients);
    return;
#else
    CCGS_THROW("render::Backward: state on " << state.device.ToString() << " but this build has no CUDA back end");
#endif
  }
  BackwardCpu(gaussians, state, output_gradients, gradients);
}

BlendWeightCost AddBlendWeights(const ForwardState& state, const std::int32_t* pixel_class, const ClassSlots& slots) {
  CCGS_CHECK(pixel_class != nullptr && slots.label != nullptr && slots.weight != nullptr && slots.other != nullptr &&
                 slots.slots > 0,
             "render::AddBlendWeights: null argument or no slots");
  if (state.device.is_cuda()) {
#if defined(CCGS_RENDER_CUDA)
    return AddBlendWeightsCuda(state, pixel_class, slots);
#else
    CCGS_THROW("render::AddBlendWeights: a " << state.device.ToString() << " state in a build without CUDA");
#endif
  }
  return AddBlendWeightsCpu(state, pixel_class, slots);
}

}  // namespace ccgs::render
