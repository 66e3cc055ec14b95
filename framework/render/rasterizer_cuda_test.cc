// CPU-vs-CUDA parity of the rasteriser on the same inputs: images, saved state and every gradient
// group. Skips when the build has no CUDA back end or the machine has no GPU.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "framework/core/device.h"
#include "framework/render/device_array.h"
#include "framework/render/random_scene.h"
#include "framework/render/rasterizer.h"

using namespace ccgs;
using namespace ccgs::render;

namespace {

struct HostRun {
  std::vector<float> color, features, depth, alpha;
  std::vector<std::int32_t> radii, sorted_ids, tile_ranges;
  std::int64_t intersections = 0;
  std::vector<float> v_means, v_log_scales, v_quats, v_opacity, v_sh, v_features, v_means2d;
};

// Renders and differentiates on `device`, copying everything back to the host.
HostRun RunOn(core::Device device, const RenderCamera& camera, const SceneBuffers<float>& scene,
              const RenderOptions& options, const std::vector<float>& w_color, const std::vector<float>& w_features,
              const std::vector<float>& w_depth, const std::vector<float>& w_alpha) {
  auto up = [&](const std::vector<float>& v) {
    DeviceArray<float> a(device);
    a.CopyFromHost(v);
    return a;
  };
  auto blank = [&](std::size_t n) {
    DeviceArray<float> a(device);
    a.Resize(n);
    return a;
  };
  DeviceArray<float> means = up(scene.means), log_scales = up(scene.log_scales), quats = up(scene.quats),
                     opacity = up(scene.opacity_logits), sh = up(scene.sh), features = up(scene.features);
  GaussianParams g = scene.View();
  g.means = means.data();
  g.log_scales = log_scales.data();
  g.quats = quats.data();
  g.opacity_logits = opacity.data();
  g.sh = sh.data();
  g.features = features.data();
  const std::size_t px = static_cast<std::size_t>(camera.width) * camera.height;
  const std::size_t n = static_cast<std::size_t>(scene.count);
  DeviceArray<float> color = blank(px * 3), feat = blank(px * scene.feature_dim), depth = blank(px), alpha = blank(px);
  ForwardState state;
  Forward(device, camera, g, options, {color.data(), feat.data(), depth.data(), alpha.data()}, &state);
  DeviceArray<float> wc = up(w_color), wf = up(w_features), wd = up(w_depth), wa = up(w_alpha);
  DeviceArray<float> v_means = blank(n * 3), v_log_scales = blank(n * 3), v_quats = blank(n * 4), v_opacity = blank(n),
                     v_sh = blank(n * scene.sh_coefficients * 3), v_features = blank(n * scene.feature_dim),
                     v_means2d = blank(n * 2);
  Backward(g, state, {wc.data(), wf.data(), wd.data(), wa.data()},
           {v_means.data(), v_log_scales.data(), v_quats.data(), v_opacity.data(), v_sh.data(), v_features.data(),
            v_means2d.data()});
  HostRun r;
  r.color = color.ToHost();
  r.features = feat.ToHost();
  r.depth = depth.ToHost();
  r.alpha = alpha.ToHost();
  r.radii = state.radii.ToHost();
  r.sorted_ids = state.sorted_ids.ToHost();
  r.tile_ranges = state.tile_ranges.ToHost();
  r.intersections = state.intersection_count;
  r.v_means = v_means.ToHost();
  r.v_log_scales = v_log_scales.ToHost();
  r.v_quats = v_quats.ToHost();
  r.v_opacity = v_opacity.ToHost();
  r.v_sh = v_sh.ToHost();
  r.v_features = v_features.ToHost();
  r.v_means2d = v_means2d.ToHost();
  return r;
}

double RelativeError(const std::vector<float>& a, const std::vector<float>& b) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    num += double(a[i] - b[i]) * (a[i] - b[i]);
    den += double(b[i]) * b[i];
  }
  return std::sqrt(num / std::max(den, 1e-30));
}

double MaxAbsDifference(const std::vector<float>& a, const std::vector<float>& b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, double(std::abs(a[i] - b[i])));
  return worst;
}

class CudaParity : public ::testing::TestWithParam<int> {
 protected:
  void SetUp() override {
    if (!core::CudaCompiledIn()) GTEST_SKIP() << "this build has no CUDA back end";
    if (core::CudaDeviceCount() == 0) GTEST_SKIP() << "no CUDA device on this machine";
  }
};

}  // namespace

TEST_P(CudaParity, ImagesStateAndGradientsMatchTheCpuBackEnd) {
  const int feature_dim = GetParam();
  const double eye[3] = {0.2, -0.3, -0.5}, target[3] = {0.0, 0.0, 3.0};
  const RenderCamera camera = RenderCamera::FromSdk(LookAtCamera(83, 61, 70.0, eye, target));
  const SceneBuffers<float> scene = RandomScene<float>(camera, 2000, 3, feature_dim, 17, 1.0, 6.0, 2.5);
  RenderOptions options;
  options.background = {0.1f, 0.4f, 0.7f};
  const std::size_t px = static_cast<std::size_t>(camera.width) * camera.height;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> wc(px * 3), wf(px * feature_dim), wd(px), wa(px);
  for (auto* v : {&wc, &wf, &wd, &wa})
    for (float& x : *v) x = u(rng);
  const HostRun cpu = RunOn(core::Device{}, camera, scene, options, wc, wf, wd, wa);
  const HostRun gpu = RunOn(core::Device{core::DeviceType::kCuda, 0}, camera, scene, options, wc, wf, wd, wa);

  // Projection and binning are the same formulas; only FMA contraction on the GPU can move a
  // value by an ulp, which could flip a radius at an exact integer or swap two Gaussians of equal
  // depth. Allow one such event in a thousand.
  int radius_mismatches = 0;
  for (std::size_t i = 0; i < cpu.radii.size(); ++i) radius_mismatches += cpu.radii[i] != gpu.radii[i];
  EXPECT_LE(radius_mismatches, scene.count / 1000);
  EXPECT_NEAR(double(gpu.intersections), double(cpu.intersections), cpu.intersections / 1000.0);
  if (radius_mismatches == 0) {
    EXPECT_EQ(cpu.tile_ranges, gpu.tile_ranges);
    ASSERT_EQ(cpu.sorted_ids.size(), gpu.sorted_ids.size());
    std::size_t same = 0;
    for (std::size_t i = 0; i < cpu.sorted_ids.size(); ++i) same += cpu.sorted_ids[i] == gpu.sorted_ids[i];
    EXPECT_GE(same, cpu.sorted_ids.size() - cpu.sorted_ids.size() / 1000);
  }
  // Images: the exp and sqrt of the two math libraries differ by an ulp or two, and FMA
  // contraction on the GPU reorders rounding; 1e-4 absolute on values of order 1 leaves room for
  // that while catching any real difference (one Gaussian more or less moves a pixel by > 1/255).
  EXPECT_LT(MaxAbsDifference(cpu.color, gpu.color), 1e-4);
  EXPECT_LT(MaxAbsDifference(cpu.alpha, gpu.alpha), 1e-4);
  EXPECT_LT(MaxAbsDifference(cpu.depth, gpu.depth), 1e-3);  // depth values up to 6
  EXPECT_LT(MaxAbsDifference(cpu.features, gpu.features), 3e-4);  // |features| up to ~3
  // Gradients are sums over many pixels added in a different order (atomics, warp reductions):
  // compare normwise.
  EXPECT_LT(RelativeError(gpu.v_means, cpu.v_means), 1e-3);
  EXPECT_LT(RelativeError(gpu.v_log_scales, cpu.v_log_scales), 1e-3);
  EXPECT_LT(RelativeError(gpu.v_quats, cpu.v_quats), 1e-3);
  EXPECT_LT(RelativeError(gpu.v_opacity, cpu.v_opacity), 1e-3);
  EXPECT_LT(RelativeError(gpu.v_sh, cpu.v_sh), 1e-3);
  if (feature_dim > 0) {
    EXPECT_LT(RelativeError(gpu.v_features, cpu.v_features), 1e-3);
  }
  EXPECT_LT(RelativeError(gpu.v_means2d, cpu.v_means2d), 1e-3);
}

// 16 (the identity encoding, compile-time path), 0 (RGB only) and 5 (run-time channel count).
INSTANTIATE_TEST_SUITE_P(FeatureDims, CudaParity, ::testing::Values(16, 0, 5));
