// Rasteriser tests: finite-difference gradient checks of every parameter group (in double
// precision, where a central difference is accurate to ~1e-9), float-vs-double agreement, and
// forward checks against cases with known answers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "framework/render/projection_impl.h"
#include "framework/render/random_scene.h"
#include "framework/render/rasterize_impl.h"
#include "framework/render/rasterizer.h"
#include "framework/render/rasterizer_cpu.h"
#include "framework/render/sh_impl.h"

using namespace ccgs;
using namespace ccgs::render;

namespace {

template <typename T>
struct Images {
  std::vector<T> color, features, depth, alpha;
};

template <typename T>
Images<T> Render(const RenderCamera& camera, const SceneBuffers<T>& scene, const RenderOptions& options,
                 ForwardStateT<T>* state) {
  const std::size_t pixels = static_cast<std::size_t>(camera.width) * camera.height;
  Images<T> im;
  im.color.assign(pixels * 3, T(-1));
  im.features.assign(pixels * scene.feature_dim, T(-1));
  im.depth.assign(pixels, T(-1));
  im.alpha.assign(pixels, T(-1));
  RenderOutputsT<T> out;
  out.color = im.color.data();
  out.features = scene.feature_dim > 0 ? im.features.data() : nullptr;
  out.depth = im.depth.data();
  out.alpha = im.alpha.data();
  CheckForwardInputs(camera, scene.View(), options);
  ForwardCpu(camera, scene.View(), options, out, state);
  return im;
}

// Weights of the scalar test loss L = sum(w . outputs) over all four outputs.
struct Weights {
  std::vector<double> color, features, depth, alpha;
};

Weights RandomWeights(const RenderCamera& camera, int feature_dim, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::size_t pixels = static_cast<std::size_t>(camera.width) * camera.height;
  Weights w;
  for (auto* v : {&w.color, &w.features, &w.depth, &w.alpha}) v->clear();
  for (std::size_t i = 0; i < pixels * 3; ++i) w.color.push_back(u(rng));
  for (std::size_t i = 0; i < pixels * feature_dim; ++i) w.features.push_back(u(rng));
  for (std::size_t i = 0; i < pixels; ++i) w.depth.push_back(0.3 * u(rng));
  for (std::size_t i = 0; i < pixels; ++i) w.alpha.push_back(u(rng));
  return w;
}

template <typename T>
double Loss(const Images<T>& im, const Weights& w) {
  double sum = 0;
  for (std::size_t i = 0; i < im.color.size(); ++i) sum += w.color[i] * im.color[i];
  for (std::size_t i = 0; i < w.features.size(); ++i) sum += w.features[i] * im.features[i];
  for (std::size_t i = 0; i < im.depth.size(); ++i) sum += w.depth[i] * im.depth[i];
  for (std::size_t i = 0; i < im.alpha.size(); ++i) sum += w.alpha[i] * im.alpha[i];
  return sum;
}

template <typename T>
struct Gradients {
  std::vector<T> means, log_scales, quats, opacity_logits, sh, features, means2d;
};

template <typename T>
Gradients<T> AnalyticGradients(const RenderCamera& camera, const SceneBuffers<T>& scene,
                               const RenderOptions& options, const Weights& w) {
  ForwardStateT<T> state;
  Render(camera, scene, options, &state);
  const std::int64_t n = scene.count;
  Gradients<T> g;
  g.means.assign(n * 3, T(7));  // garbage: Backward must overwrite
  g.log_scales.assign(n * 3, T(7));
  g.quats.assign(n * 4, T(7));
  g.opacity_logits.assign(n, T(7));
  g.sh.assign(n * scene.sh_coefficients * 3, T(7));
  g.features.assign(n * scene.feature_dim, T(7));
  g.means2d.assign(n * 2, T(7));
  const std::vector<T> wc(w.color.begin(), w.color.end()), wf(w.features.begin(), w.features.end()),
      wd(w.depth.begin(), w.depth.end()), wa(w.alpha.begin(), w.alpha.end());
  OutputGradientsT<T> og{wc.data(), scene.feature_dim > 0 ? wf.data() : nullptr, wd.data(), wa.data()};
  GaussianGradientsT<T> out{g.means.data(), g.log_scales.data(),     g.quats.data(),   g.opacity_logits.data(),
                            g.sh.data(),    g.features.data(),       g.means2d.data()};
  CheckBackwardInputs(scene.View(), state);
  BackwardCpu(scene.View(), state, og, out);
  return g;
}

struct Tolerance {
  double eps = 1e-6;
  double rtol = 1e-5;
  double atol = 1e-6;
};

// Central differences of the loss for every element of `param`, against `analytic`. Returns the
// largest |analytic| so callers can insist the group was actually exercised.
double CheckGroup(const std::string& name, const RenderCamera& camera, SceneBuffers<double>* scene,
                  std::vector<double>* param, const std::vector<double>& analytic, const RenderOptions& options,
                  const Weights& w, const Tolerance& tol) {
  EXPECT_EQ(param->size(), analytic.size()) << name;
  double largest = 0;
  for (std::size_t j = 0; j < param->size(); ++j) {
    const double original = (*param)[j];
    ForwardStateT<double> state;
    (*param)[j] = original + tol.eps;
    const double plus = Loss(Render(camera, *scene, options, &state), w);
    (*param)[j] = original - tol.eps;
    const double minus = Loss(Render(camera, *scene, options, &state), w);
    (*param)[j] = original;
    const double fd = (plus - minus) / (2 * tol.eps);
    const double an = analytic[j];
    EXPECT_NEAR(an, fd, tol.atol + tol.rtol * std::max(std::abs(fd), std::abs(an))) << name << "[" << j << "]";
    largest = std::max(largest, std::abs(an));
  }
  return largest;
}

RenderCamera TestCamera(int width = 32, int height = 32) {
  const double eye[3] = {0.3, -0.4, -3.0}, target[3] = {0.05, 0.1, 0.0};
  sdk::Camera cam = LookAtCamera(width, height, 30.0, eye, target);
  cam.cx += 0.7;  // off-centre principal point: exercises the asymmetric Jacobian limits
  return RenderCamera::FromSdk(cam);
}

// World point of camera-space point pc.
template <typename T>
void CameraToWorld(const RenderCamera& camera, const double pc[3], T* world) {
  const auto& m = camera.world_to_camera;
  for (int r = 0; r < 3; ++r) {
    double v = 0;
    for (int k = 0; k < 3; ++k) v += m[k * 4 + r] * (pc[k] - m[k * 4 + 3]);
    world[r] = T(v);
  }
}

// Random Gaussians plus one whose centre lies outside the Jacobian's clamp limit but whose
// footprint still reaches into the image.
SceneBuffers<double> GradientScene(const RenderCamera& camera, int sh_degree, int feature_dim, std::uint32_t seed) {
  SceneBuffers<double> s = RandomScene<double>(camera, 6, sh_degree, feature_dim, seed, 2.0, 4.0, 3.5);
  s.Resize(7);
  const double pc[3] = {0.8 * 3.0, 0.1 * 3.0, 3.0};
  CameraToWorld(camera, pc, &s.means[18]);
  s.log_scales[18] = std::log(0.6);
  s.log_scales[19] = std::log(0.3);
  s.log_scales[20] = std::log(0.4);
  s.quats[24] = 0.9;
  s.quats[25] = 0.2;
  s.quats[26] = -0.3;
  s.quats[27] = 0.1;
  s.opacity_logits[6] = 0.5;
  std::mt19937 rng(seed + 1);
  std::normal_distribution<double> normal(0.0, 0.5);
  for (int k = 0; k < s.sh_coefficients * 3; ++k) s.sh[6 * s.sh_coefficients * 3 + k] = normal(rng);
  for (int d = 0; d < feature_dim; ++d) s.features[6 * feature_dim + d] = normal(rng);
  return s;
}

void CheckAllGroups(const RenderCamera& camera, SceneBuffers<double> scene, const RenderOptions& options,
                    std::uint32_t seed, const Tolerance& tol = {}) {
  const Weights w = RandomWeights(camera, scene.feature_dim, seed);
  const Gradients<double> g = AnalyticGradients(camera, scene, options, w);
  EXPECT_GT(CheckGroup("means", camera, &scene, &scene.means, g.means, options, w, tol), 1e-2);
  EXPECT_GT(CheckGroup("log_scales", camera, &scene, &scene.log_scales, g.log_scales, options, w, tol), 1e-2);
  EXPECT_GT(CheckGroup("quats", camera, &scene, &scene.quats, g.quats, options, w, tol), 1e-2);
  EXPECT_GT(CheckGroup("opacity_logits", camera, &scene, &scene.opacity_logits, g.opacity_logits, options, w, tol),
            1e-2);
  EXPECT_GT(CheckGroup("sh", camera, &scene, &scene.sh, g.sh, options, w, tol), 1e-2);
  if (scene.feature_dim > 0) {
    EXPECT_GT(CheckGroup("features", camera, &scene, &scene.features, g.features, options, w, tol), 1e-2);
  }
}

std::int64_t DrawnCount(const ForwardStateT<double>& state) {
  std::int64_t drawn = 0;
  for (std::int64_t i = 0; i < state.count; ++i) drawn += state.radii.data()[i] > 0;
  return drawn;
}

}  // namespace

TEST(RasterizerGradients, EveryGroupShDegree3WithFeatures) {
  const RenderCamera camera = TestCamera();
  RenderOptions options;
  options.background = {0.2f, 0.5f, 0.7f};
  const SceneBuffers<double> scene = GradientScene(camera, 3, 16, 11);
  ForwardStateT<double> state;
  Render(camera, scene, options, &state);
  ASSERT_EQ(DrawnCount(state), scene.count);  // every Gaussian (the clamped one too) is exercised
  CheckAllGroups(camera, scene, options, 5);
}

TEST(RasterizerGradients, EveryGroupShDegree0) {
  const RenderCamera camera = TestCamera();
  RenderOptions options;
  options.background = {1.0f, 0.0f, 0.3f};
  CheckAllGroups(camera, GradientScene(camera, 0, 3, 23), options, 6);
}

TEST(RasterizerGradients, InactiveShCoefficientsGetZero) {
  const RenderCamera camera = TestCamera();
  SceneBuffers<double> scene = GradientScene(camera, 3, 0, 31);
  scene.sh_degree = 1;  // stride 16, active 4
  const Weights w = RandomWeights(camera, 0, 8);
  const Gradients<double> g = AnalyticGradients(camera, scene, RenderOptions{}, w);
  for (std::int64_t i = 0; i < scene.count; ++i)
    for (int k = 4 * 3; k < 16 * 3; ++k) EXPECT_EQ(g.sh[i * 48 + k], 0.0);
  EXPECT_GT(CheckGroup("sh", camera, &scene, &scene.sh, g.sh, RenderOptions{}, w, Tolerance{}), 1e-2);
}

TEST(RasterizerGradients, DenseSceneWithEarlyTermination) {
  const RenderCamera camera = TestCamera();
  SceneBuffers<double> scene = RandomScene<double>(camera, 30, 1, 2, 77, 2.0, 4.0, 6.0);
  for (auto& o : scene.opacity_logits) o = 2.5 + 0.3 * o;  // opacity ~0.9: pixels saturate
  ForwardStateT<double> state;
  Render(camera, scene, RenderOptions{}, &state);
  // Some pixel stopped early (T below 1e-4 before its list ended).
  int stopped = 0;
  for (int p = 0; p < camera.width * camera.height; ++p) {
    const int tile = (p / camera.width / kTileSize) * camera.tiles_x() + (p % camera.width) / kTileSize;
    const int listed = state.tile_ranges.data()[2 * tile + 1] - state.tile_ranges.data()[2 * tile];
    EXPECT_GE(state.final_transmittance.data()[p], kMinTransmittance);
    stopped += state.last_contributor.data()[p] < listed && state.final_transmittance.data()[p] < 1e-2;
  }
  EXPECT_GT(stopped, 0);
  const Weights w = RandomWeights(camera, 2, 9);
  const Gradients<double> g = AnalyticGradients(camera, scene, RenderOptions{}, w);
  const Tolerance tol;
  EXPECT_GT(CheckGroup("means", camera, &scene, &scene.means, g.means, RenderOptions{}, w, tol), 1e-2);
  EXPECT_GT(CheckGroup("opacity_logits", camera, &scene, &scene.opacity_logits, g.opacity_logits, RenderOptions{},
                       w, tol),
            1e-2);
  EXPECT_GT(CheckGroup("log_scales", camera, &scene, &scene.log_scales, g.log_scales, RenderOptions{}, w, tol), 1e-2);
}

TEST(RasterizerGradients, FloatMatchesDouble) {
  const RenderCamera camera = TestCamera(48, 40);
  RenderOptions options;
  options.background = {0.1f, 0.2f, 0.3f};
  const SceneBuffers<double> sd = RandomScene<double>(camera, 60, 3, 16, 5, 1.5, 5.0, 3.0);
  const SceneBuffers<float> sf = sd.Cast<float>();
  const Weights w = RandomWeights(camera, 16, 4);
  ForwardStateT<double> state_d;
  ForwardStateT<float> state_f;
  const Images<double> im_d = Render(camera, sd, options, &state_d);
  const Images<float> im_f = Render(camera, sf, options, &state_f);
  for (std::size_t i = 0; i < im_d.color.size(); ++i) ASSERT_NEAR(im_f.color[i], im_d.color[i], 1e-4);
  for (std::size_t i = 0; i < im_d.features.size(); ++i) ASSERT_NEAR(im_f.features[i], im_d.features[i], 1e-4);
  const Gradients<double> gd = AnalyticGradients(camera, sd, options, w);
  const Gradients<float> gf = AnalyticGradients(camera, sf, options, w);
  auto relative_error = [](const std::vector<float>& f, const std::vector<double>& d) {
    double num = 0, den = 0;
    for (std::size_t i = 0; i < d.size(); ++i) {
      num += (f[i] - d[i]) * (f[i] - d[i]);
      den += d[i] * d[i];
    }
    return std::sqrt(num / std::max(den, 1e-30));
  };
  // Float recovers transmittance by division over up to a few dozen layers: ~1e-5 relative.
  EXPECT_LT(relative_error(gf.means, gd.means), 1e-3);
  EXPECT_LT(relative_error(gf.log_scales, gd.log_scales), 1e-3);
  EXPECT_LT(relative_error(gf.quats, gd.quats), 1e-3);
  EXPECT_LT(relative_error(gf.opacity_logits, gd.opacity_logits), 1e-3);
  EXPECT_LT(relative_error(gf.sh, gd.sh), 1e-3);
  EXPECT_LT(relative_error(gf.features, gd.features), 1e-3);
  EXPECT_LT(relative_error(gf.means2d, gd.means2d), 1e-3);
}

TEST(RasterizerGradients, IndependentOfThreadCount) {
  const RenderCamera camera = TestCamera(64, 48);
  const SceneBuffers<float> scene = RandomScene<float>(camera, 300, 2, 4, 3);
  const Weights w = RandomWeights(camera, 4, 2);
  core::SetThreadCount(1);
  ForwardStateT<float> s1;
  const Images<float> a = Render(camera, scene, RenderOptions{}, &s1);
  const Gradients<float> ga = AnalyticGradients(camera, scene, RenderOptions{}, w);
  core::SetThreadCount(2);
  ForwardStateT<float> s2;
  const Images<float> b = Render(camera, scene, RenderOptions{}, &s2);
  const Gradients<float> gb = AnalyticGradients(camera, scene, RenderOptions{}, w);
  EXPECT_EQ(a.color, b.color);  // the forward pass is deterministic
  EXPECT_EQ(a.features, b.features);
  for (std::size_t i = 0; i < ga.means.size(); ++i)
    EXPECT_NEAR(ga.means[i], gb.means[i], 1e-4 * (1 + std::abs(ga.means[i])));  // atomic-add order only
}

// --- Forward against known answers -----------------------------------------------------------

namespace {

// A camera at the origin looking down +z (identity pose).
RenderCamera IdentityCamera(int width, int height, float focal) {
  sdk::Camera cam;
  cam.width = width;
  cam.height = height;
  cam.fx = cam.fy = focal;
  cam.cx = width / 2;
  cam.cy = height / 2;
  return RenderCamera::FromSdk(cam);
}

SceneBuffers<double> SingleGaussian(double x, double y, double z, double scale, double opacity, double dc_r) {
  SceneBuffers<double> s;
  s.sh_degree = 0;
  s.sh_coefficients = 1;
  s.feature_dim = 2;
  s.Resize(1);
  s.means = {x, y, z};
  s.log_scales = {std::log(scale), std::log(scale), std::log(scale)};
  s.quats = {1, 0, 0, 0};
  s.opacity_logits = {std::log(opacity / (1 - opacity))};
  s.sh = {dc_r, 0, 0};
  s.features = {1.5, -2.0};
  return s;
}

void Append(SceneBuffers<double>* s, const SceneBuffers<double>& o) {
  s->count += o.count;
  for (auto [dst, src] : {std::pair{&s->means, &o.means}, {&s->log_scales, &o.log_scales}, {&s->quats, &o.quats},
                          {&s->opacity_logits, &o.opacity_logits}, {&s->sh, &o.sh}, {&s->features, &o.features}})
    dst->insert(dst->end(), src->begin(), src->end());
}

}  // namespace

TEST(RasterizerForward, SingleIsotropicGaussianPeakAndFalloff) {
  const RenderCamera camera = IdentityCamera(64, 48, 50.0f);
  const double z = 2.0, scale = 0.1, opacity = 0.7, dc = 0.8;
  const SceneBuffers<double> scene = SingleGaussian(0, 0, z, scale, opacity, dc);
  RenderOptions options;
  options.background = {0.125f, 0.25f, 0.375f};  // exact in float: the options are float
  ForwardStateT<double> state;
  const Images<double> im = Render(camera, scene, options, &state);
  const double sigma2 = std::pow(50.0 * scale / z, 2) + double(options.low_pass);  // projected + low-pass
  EXPECT_EQ(state.radii.data()[0], static_cast<int>(std::ceil(3 * std::sqrt(sigma2))));
  const int cx = 32, cy = 24;
  const double red = 0.5 + kShC0 * dc, green = 0.5;
  auto at = [&](int x, int y) { return static_cast<std::size_t>(y) * 64 + x; };
  // Peak: alpha = opacity exactly.
  EXPECT_NEAR(im.alpha[at(cx, cy)], opacity, 1e-12);
  EXPECT_NEAR(im.color[at(cx, cy) * 3], opacity * red + (1 - opacity) * 0.125, 1e-12);
  EXPECT_NEAR(im.color[at(cx, cy) * 3 + 1], opacity * green + (1 - opacity) * 0.25, 1e-12);
  EXPECT_NEAR(im.depth[at(cx, cy)], opacity * z, 1e-12);
  EXPECT_NEAR(im.features[at(cx, cy) * 2 + 1], opacity * -2.0, 1e-12);
  // Three pixels to the right and two down: Gaussian falloff of the isotropic footprint.
  const double a = opacity * std::exp(-0.5 * (9 + 4) / sigma2);
  EXPECT_NEAR(im.alpha[at(cx + 3, cy + 2)], a, 1e-12);
  EXPECT_NEAR(im.color[at(cx + 3, cy + 2) * 3], a * red + (1 - a) * 0.125, 1e-12);
  // Far corner: background.
  EXPECT_EQ(im.alpha[at(0, 0)], 0.0);
  EXPECT_EQ(im.color[at(0, 0) * 3 + 2], 0.375);
}

TEST(RasterizerForward, NearerGaussianOccludesWhateverTheInputOrder) {
  const RenderCamera camera = IdentityCamera(32, 32, 40.0f);
  const SceneBuffers<double> front = SingleGaussian(0, 0, 2.0, 0.2, 0.9, 1.5);   // red-ish
  SceneBuffers<double> back = SingleGaussian(0, 0, 4.0, 0.4, 0.9, -1.5);         // dark red
  back.sh = {-1.5, 1.5, 0};  // green-ish
  SceneBuffers<double> ab = front, ba = back;
  Append(&ab, back);
  Append(&ba, front);
  ForwardStateT<double> s1, s2;
  const Images<double> i1 = Render(camera, ab, RenderOptions{}, &s1);
  const Images<double> i2 = Render(camera, ba, RenderOptions{}, &s2);
  const std::size_t c = 16 * 32 + 16;
  const double red_front = 0.5 + kShC0 * 1.5, red_back = std::max(0.0, 0.5 - kShC0 * 1.5);
  // Front contributes 0.9, back 0.9 of the remaining 0.1.
  EXPECT_NEAR(i1.color[c * 3], 0.9 * red_front + 0.1 * 0.9 * red_back, 1e-12);
  EXPECT_NEAR(i1.color[c * 3 + 1], 0.9 * 0.5 + 0.1 * 0.9 * (0.5 + kShC0 * 1.5), 1e-12);
  EXPECT_NEAR(i1.depth[c], 0.9 * 2.0 + 0.09 * 4.0, 1e-12);
  for (std::size_t i = 0; i < i1.color.size(); ++i) EXPECT_NEAR(i1.color[i], i2.color[i], 1e-12);
  for (std::size_t i = 0; i < i1.depth.size(); ++i) EXPECT_NEAR(i1.depth[i], i2.depth[i], 1e-12);
}

TEST(RasterizerForward, GaussiansBehindOrBesideTheCameraAreCulled) {
  const RenderCamera camera = IdentityCamera(32, 32, 40.0f);
  SceneBuffers<double> scene = SingleGaussian(0, 0, -2.0, 0.2, 0.9, 1.0);  // behind
  Append(&scene, SingleGaussian(50.0, 0, 2.0, 0.05, 0.9, 1.0));           // far to the side
  Append(&scene, SingleGaussian(0, 0, 0.005, 0.01, 0.9, 1.0));            // closer than the near plane
  Append(&scene, SingleGaussian(1e7, -1e7, 0.02, 0.01, 0.9, 1.0));        // projects ~1e10 px away
  RenderOptions options;
  options.background = {0.25f, 0.5f, 0.75f};
  ForwardStateT<double> state;
  const Images<double> im = Render(camera, scene, options, &state);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(state.radii.data()[i], 0) << i;
  EXPECT_EQ(state.intersection_count, 0);
  for (std::size_t p = 0; p < im.alpha.size(); ++p) {
    ASSERT_EQ(im.alpha[p], 0.0);
    ASSERT_NEAR(im.color[p * 3 + 2], 0.75, 1e-7);
  }
  // Their gradients are zero, not left untouched.
  const Gradients<double> g = AnalyticGradients(camera, scene, options, RandomWeights(camera, 2, 1));
  for (double v : g.means) EXPECT_EQ(v, 0.0);
  for (double v : g.opacity_logits) EXPECT_EQ(v, 0.0);
}

// Largest colour difference between a render and the per-pixel reference: every pixel blends, in
// (depth, index) order, every Gaussian whose tile rectangle holds the pixel's tile, in T.
template <typename T>
double WorstAgainstPerPixelReference(const RenderCamera& camera, const SceneBuffers<T>& scene) {
  RenderOptions options;
  options.background = {0.375f, 0.375f, 0.375f};
  ForwardStateT<T> state;
  const Images<T> im = Render(camera, scene, options, &state);
  std::int64_t touched = 0;
  for (std::int64_t i = 0; i < scene.count; ++i) touched += state.tiles_touched.data()[i];
  EXPECT_EQ(state.intersection_count, touched);
  std::vector<int> order(scene.count);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return state.depths.data()[a] < state.depths.data()[b]; });
  double worst = 0;
  for (int py = 0; py < camera.height; ++py)
    for (int px = 0; px < camera.width; ++px) {
      const int tx = px / kTileSize, ty = py / kTileSize;
      T trans = 1, acc[3] = {0, 0, 0};
      for (int i : order) {
        const int r = state.radii.data()[i];
        if (r == 0) continue;
        const Vec2<T> m{state.means2d.data()[2 * i], state.means2d.data()[2 * i + 1]};
        int x0, y0, x1, y1;
        TileRect(m, r, camera.tiles_x(), camera.tiles_y(), kTileSize, &x0, &y0, &x1, &y1);
        if (tx < x0 || tx >= x1 || ty < y0 || ty >= y1) continue;
        const Sym2<T> q{state.conics.data()[3 * i], state.conics.data()[3 * i + 1], state.conics.data()[3 * i + 2]};
        T alpha, vis;
        if (!GaussianAlpha(m, q, state.opacities.data()[i], T(px), T(py), &alpha, &vis)) continue;
        if (trans * (1 - alpha) < T(kMinTransmittance)) break;
        for (int c = 0; c < 3; ++c) acc[c] += alpha * trans * state.colors.data()[3 * i + c];
        trans *= 1 - alpha;
      }
      const std::size_t p = static_cast<std::size_t>(py) * camera.width + px;
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(double(im.color[p * 3 + c]) - double(acc[c] + trans * T(0.375))));
    }
  return worst;
}

TEST(RasterizerForward, TiledRenderEqualsPerPixelReference) {
  // The tile lists (and the CPU's per-block entry lists) must reproduce the reference exactly.
  const RenderCamera camera = TestCamera(70, 45);  // partial tiles at the right and bottom edges
  EXPECT_LT(WorstAgainstPerPixelReference(camera, RandomScene<double>(camera, 200, 1, 3, 42, 1.0, 6.0, 4.0)), 1e-12);
}

TEST(RasterizerForward, ElongatedFloatGaussiansMatchThePerPixelReference) {
  // Strongly anisotropic footprints in float: the per-block culling of the CPU back end must not
  // drop a contributor (one at the 1/255 edge would change a channel by ~4e-3).
  const RenderCamera camera = TestCamera(70, 45);
  SceneBuffers<float> scene = RandomScene<float>(camera, 300, 1, 3, 7, 1.0, 6.0, 3.0);
  for (std::int64_t i = 0; i < scene.count; ++i) {
    scene.log_scales[3 * i] += 1.5f + 0.5f * float(i % 3);
    scene.log_scales[3 * i + 1] -= 1.0f;
  }
  EXPECT_LT(WorstAgainstPerPixelReference(camera, scene), 1e-5);
}

TEST(RasterizerForward, PublicFloatApiMatchesAndReusesState) {
  const RenderCamera camera = TestCamera(40, 30);
  const SceneBuffers<float> scene = RandomScene<float>(camera, 100, 3, 16, 9);
  std::vector<float> color(40 * 30 * 3), features(40 * 30 * 16), depth(40 * 30), alpha(40 * 30);
  ForwardState state;
  Forward(core::Device{}, camera, scene.View(), RenderOptions{}, {color.data(), features.data(), depth.data(), alpha.data()},
          &state);
  ForwardStateT<float> reference;
  const Images<float> im = Render(camera, scene, RenderOptions{}, &reference);
  EXPECT_EQ(color, im.color);
  EXPECT_EQ(features, im.features);
  EXPECT_EQ(state.count, 100);
  const std::size_t bytes = state.bytes();
  Forward(core::Device{}, camera, scene.View(), RenderOptions{}, {color.data(), nullptr, nullptr, nullptr}, &state);
  EXPECT_EQ(state.bytes(), bytes);  // same size again: no reallocation
  std::vector<float> v_means(300), v_means2d(200);
  GaussianGradients grads;
  grads.v_means = v_means.data();
  grads.v_means2d = v_means2d.data();
  std::vector<float> v_color(color.size(), 1.0f);
  Backward(scene.View(), state, {v_color.data(), nullptr, nullptr, nullptr}, grads);
  double norm = 0;
  for (float v : v_means2d) norm += std::abs(v);
  EXPECT_GT(norm, 0.0);
}

// Forward without the blend (the lifting vote's form) builds the same tile lists, and the blend
// weights summed over them are those of a blended Forward; it writes no image and Backward
// refuses its state.
TEST(RasterizerForward, WithoutTheBlendTheTileListsAndBlendWeightsAreTheSame) {
  const RenderCamera camera = TestCamera(48, 40);
  const SceneBuffers<float> scene = RandomScene<float>(camera, 400, 1, 0, 21);
  ForwardState blended, lists_only;
  std::vector<float> alpha(48 * 40);
  Forward(core::Device{}, camera, scene.View(), RenderOptions{}, {nullptr, nullptr, nullptr, alpha.data()}, &blended);
  RenderOptions no_blend;
  no_blend.blend = false;
  Forward(core::Device{}, camera, scene.View(), no_blend, {}, &lists_only);
  ASSERT_GT(blended.intersection_count, 400);
  EXPECT_EQ(lists_only.intersection_count, blended.intersection_count);
  EXPECT_EQ(lists_only.sorted_ids.ToHost(), blended.sorted_ids.ToHost());
  EXPECT_EQ(lists_only.tile_ranges.ToHost(), blended.tile_ranges.ToHost());
  std::vector<std::int32_t> classes(48 * 40);
  for (int p = 0; p < 48 * 40; ++p) classes[p] = (p % 48) < 24 ? 3 : 7;
  std::vector<std::vector<ClassWeight>> a, b;
  SumBlendWeights(blended, classes.data(), &a);
  SumBlendWeights(lists_only, classes.data(), &b);
  double sum = 0;
  std::size_t entries = 0;
  for (std::size_t t = 0; t < a.size(); ++t) {
    ASSERT_EQ(a[t].size(), b[t].size()) << "tile " << t;
    for (std::size_t k = 0; k < a[t].size(); ++k) {
      EXPECT_EQ(a[t][k].gaussian, b[t][k].gaussian);
      EXPECT_EQ(a[t][k].pixel_class, b[t][k].pixel_class);
      EXPECT_EQ(a[t][k].weight, b[t][k].weight);
      sum += a[t][k].weight;
      ++entries;
    }
  }
  // The weights of a pixel sum to its alpha.
  double alpha_sum = 0;
  for (float v : alpha) alpha_sum += v;
  EXPECT_GT(entries, 400u);
  EXPECT_NEAR(sum, alpha_sum, 1e-3 * alpha_sum);
  std::vector<float> color(48 * 40 * 3);
  EXPECT_THROW(Forward(core::Device{}, camera, scene.View(), no_blend, {color.data(), nullptr, nullptr, nullptr},
                       &lists_only),
               Error);
  std::vector<float> v_means(1200);
  GaussianGradients grads;
  grads.v_means = v_means.data();
  EXPECT_THROW(Backward(scene.View(), lists_only, {color.data(), nullptr, nullptr, nullptr}, grads), Error);
}

TEST(RasterizerForward, RejectsBadInputNamingTheField) {
  const RenderCamera camera = TestCamera();
  SceneBuffers<float> scene = RandomScene<float>(camera, 3, 1, 0, 1);
  ForwardState state;
  std::vector<float> color(32 * 32 * 3);
  auto message = [&](GaussianParams g, RenderCamera cam) -> std::string {
    try {
      Forward(core::Device{}, cam, g, RenderOptions{}, {color.data(), nullptr, nullptr, nullptr}, &state);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  GaussianParams g = scene.View();
  g.sh_degree = 2;  // stride 4 cannot hold degree 2
  EXPECT_NE(message(g, camera).find("sh_coefficients"), std::string::npos);
  g = scene.View();
  g.means = nullptr;
  EXPECT_NE(message(g, camera).find("means"), std::string::npos);
  RenderCamera bad = camera;
  bad.fx = 0;
  EXPECT_NE(message(scene.View(), bad).find("focal"), std::string::npos);
  bad = camera;
  bad.world_to_camera[0] = 2;
  EXPECT_NE(message(scene.View(), bad).find("orthonormal"), std::string::npos);
  // Backward with other Gaussians than Forward's.
  Forward(core::Device{}, camera, scene.View(), RenderOptions{}, {color.data(), nullptr, nullptr, nullptr}, &state);
  GaussianParams other = scene.View();
  other.count = 2;
  EXPECT_THROW(Backward(other, state, {}, {}), Error);
}

TEST(RenderCamera, FromSdkInvertsThePose) {
  const double eye[3] = {1.0, -2.0, 0.5}, target[3] = {0.0, 0.3, 4.0};
  const sdk::Camera cam = LookAtCamera(64, 48, 60.0, eye, target);
  const RenderCamera rc = RenderCamera::FromSdk(cam);
  EXPECT_NO_THROW(rc.Check());
  for (int r = 0; r < 3; ++r) EXPECT_NEAR(rc.position[r], eye[r], 1e-6);
  // The target projects to the principal point, in front of the camera.
  const auto& m = rc.world_to_camera;
  double p[3];
  for (int r = 0; r < 3; ++r) p[r] = m[r * 4] * target[0] + m[r * 4 + 1] * target[1] + m[r * 4 + 2] * target[2] + m[r * 4 + 3];
  EXPECT_NEAR(p[0], 0.0, 1e-5);
  EXPECT_NEAR(p[1], 0.0, 1e-5);
  EXPECT_GT(p[2], 0.0);
}

TEST(RasterizerForward, EmptySceneRendersTheBackground) {
  const RenderCamera camera = TestCamera(20, 10);
  SceneBuffers<double> scene;
  scene.feature_dim = 2;
  RenderOptions options;
  options.background = {0.5f, 0.25f, 1.0f};
  ForwardStateT<double> state;
  const Images<double> im = Render(camera, scene, options, &state);
  EXPECT_EQ(state.intersection_count, 0);
  for (std::size_t p = 0; p < im.alpha.size(); ++p) {
    ASSERT_EQ(im.alpha[p], 0.0);
    ASSERT_EQ(im.depth[p], 0.0);
    ASSERT_EQ(im.color[p * 3 + 1], 0.25);
    ASSERT_EQ(im.features[p * 2], 0.0);
  }
  const Gradients<double> g = AnalyticGradients(camera, scene, options, RandomWeights(camera, 2, 1));
  EXPECT_TRUE(g.means.empty());
}
