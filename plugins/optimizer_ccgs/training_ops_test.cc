// The training ops on both back ends: CPU behaviour (sampling, scatter, fused Adam against the
// single-array update) and CPU-vs-CUDA parity of every op and of whole trainer steps on the same
// inputs. The parity tests skip when the build has no CUDA back end or the machine has no GPU.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <vector>

#include "framework/core/device.h"
#include "framework/eval/field_metrics.h"
#include "framework/render/device_array.h"
#include "plugins/optimizer_ccgs/parity_test_support.h"
#include "plugins/optimizer_ccgs/test_scene.h"
#include "plugins/optimizer_ccgs/trainer.h"
#include "plugins/optimizer_ccgs/training_ops.h"

namespace ccgs::optim {
namespace {

using render::DeviceArray;
using testing::On;
using testing::RandomFloats;
using testing::RelativeMaxError;





const core::Device kCpu{};
const core::Device kCuda{core::DeviceType::kCuda, 0};

TEST(TrainingOps, GatherSampleDrawsCandidatesAndTakesAllWhenAsked) {
  const std::vector<std::int32_t> candidates = {3, 5, 8, 9};
  const int dim = 2;
  std::vector<float> identity(10 * dim);
  for (std::size_t i = 0; i < identity.size(); ++i) identity[i] = static_cast<float>(i);
  std::vector<std::int32_t> targets = {0, 0, 0, 1, 0, 2, 0, 0, 3, 4};
  std::vector<std::int32_t> rows(100), sample_targets(100);
  std::vector<float> features(100 * dim);
  GatherSample(kCpu, 42, candidates.data(), 4, 100, identity.data(), targets.data(), dim, rows.data(), features.data(),
               sample_targets.data());
  std::set<std::int32_t> seen(rows.begin(), rows.end());
  EXPECT_EQ(seen, (std::set<std::int32_t>{3, 5, 8, 9}));  // 100 draws among 4 hit every one
  for (int j = 0; j < 100; ++j) {
    EXPECT_EQ(sample_targets[j], targets[rows[j]]);
    EXPECT_EQ(features[j * dim + 1], static_cast<float>(rows[j] * dim + 1));
  }
  // As many samples as candidates: each candidate once, in order.
  GatherSample(kCpu, 42, candidates.data(), 4, 4, identity.data(), targets.data(), dim, rows.data(), features.data(),
               sample_targets.data());
  EXPECT_EQ(std::vector<std::int32_t>(rows.begin(), rows.begin() + 4), candidates);
  // Scatter adds repeated rows up.
  std::vector<float> out(10 * dim, 0.f);
  const std::vector<std::int32_t> repeat = {2, 2, 7};
  const std::vector<float> values = {1, 2, 3, 4, 5, 6};
  ScatterAddRows(kCpu, repeat.data(), 3, values.data(), dim, out.data());
  EXPECT_EQ(out[4], 4.f);
  EXPECT_EQ(out[5], 6.f);
  EXPECT_EQ(out[14], 5.f);
  EXPECT_EQ(out[15], 6.f);
}

TEST(TrainingOps, FusedAdamMatchesPerElementUpdatesAndSkipsInactiveCoefficients) {
  const int rows = 50, stride = 6;
  std::vector<float> p = RandomFloats(rows * stride, -1, 1, 1), g = RandomFloats(rows * stride, -1, 1, 2);
  std::vector<float> m(p.size(), 0.f), v(p.size(), 0.f);
  std::vector<float> expected = p, em = m, ev = v;
  AdamGroup group;
  group.param = p.data();
  group.m = m.data();
  group.v = v.data();
  group.grad = g.data();
  group.count = static_cast<std::int64_t>(p.size());
  group.row_stride = stride;
  group.row_active = 4;
  group.row_primary = 1;
  group.primary = render::MakeAdamStep<float>(0.1f, 1);
  group.secondary = render::MakeAdamStep<float>(0.01f, 1);
  AdamGroups(kCpu, &group, 1);
  for (int e = 0; e < rows * stride; ++e) {
    const int within = e % stride;
    if (within >= 4) continue;
    render::AdamUpdate(within == 0 ? group.primary : group.secondary, g[e], &expected[e], &em[e], &ev[e]);
  }
  EXPECT_EQ(p, expected);
  // First step of Adam moves by about the rate: 0.1 for the first of each row, 0.01 for the next
  // three, nothing for the inactive two.
  EXPECT_EQ(m[4], 0.f);
  EXPECT_EQ(m[5], 0.f);
}

TEST(TrainingOpsParity, ImageLossMatchesOnCpuAndCuda) {
  CCGS_REQUIRE_GPU();
  const int w = 67, h = 45;
  const std::vector<float> rendered = RandomFloats(w * h * 3, 0, 1, 3);
  std::vector<std::uint8_t> target(w * h * 3);
  std::mt19937 rng(4);
  for (auto& t : target) t = static_cast<std::uint8_t>(rng() % 256);
  auto run = [&](core::Device device, std::vector<float>* grad) {
    DeviceArray<float> r = On(device, rendered), g(device);
    DeviceArray<std::uint8_t> t = On(device, target);
    g.Resize(rendered.size());
    DeviceArray<render::ImageLossSums> sums(device);
    sums.Resize(1);
    sums.SetZero();
    render::ImageLossInputs in{w, h, 3, r.data(), nullptr, t.data()};
    render::ImageLossWorkspace ws(device);
    render::ImageLoss(device, in, 0.2f, g.data(), sums.data(), &ws);
    *grad = g.ToHost();
    return sums.ToHost()[0];
  };
  std::vector<float> g_cpu, g_cuda;
  const render::ImageLossSums cpu = run(kCpu, &g_cpu), cuda = run(kCuda, &g_cuda);
  // Sums of ~9000 terms in a different order (threads vs warps): float rounding, well below 1e-5.
  EXPECT_NEAR(cpu.abs_difference, cuda.abs_difference, 1e-5 * cpu.abs_difference);
  EXPECT_NEAR(cpu.ssim, cuda.ssim, 1e-4 * std::abs(cpu.ssim) + 1e-3);
  // Per-element gradients come from the same body over the same blurred planes: 1e-4 relative
  // (the blur sums 11 taps in the same order; only the compilers' contractions differ).
  EXPECT_LT(RelativeMaxError(g_cpu, g_cuda), 1e-4);
}

TEST(TrainingOpsParity, LossesStatisticsAndAdamMatchOnCpuAndCuda) {
  CCGS_REQUIRE_GPU();
  const int count = 5000, dim = 16, classes = 7;
  const std::vector<float> features = RandomFloats(count * dim, -1, 1, 5);
  std::vector<std::int32_t> targets(count);
  for (int i = 0; i < count; ++i) targets[i] = i % 9 == 0 ? -1 : i % classes;
  const std::vector<float> weights = RandomFloats(classes * dim, -0.5, 0.5, 6), bias = RandomFloats(classes, -0.1, 0.1, 7);
  const std::vector<float> means = RandomFloats(count * 3, -2, 2, 8), points = RandomFloats(count * 3, -2, 2, 9);
  std::vector<float> normals(count * 3);
  for (int i = 0; i < count; ++i) {
    const float a = 0.3f * i;
    normals[i * 3] = std::cos(a), normals[i * 3 + 1] = std::sin(a), normals[i * 3 + 2] = 0.f;
  }
  std::vector<std::uint8_t> valid(count);
  for (int i = 0; i < count; ++i) valid[i] = i % 5 != 0;
  std::vector<std::int32_t> radii(count);
  for (int i = 0; i < count; ++i) radii[i] = i % 4;
  const std::vector<float> v_means2d = RandomFloats(count * 2, -1e-3f, 1e-3f, 10);

  struct Result {
    double ce = 0, plane = 0;
    std::vector<float> v_features, v_w, v_b, v_means, accum, counts, max_radii, param;
  };
  auto run = [&](core::Device device) {
    Result r;
    DeviceArray<float> f = On(device, features), w = On(device, weights), b = On(device, bias);
    DeviceArray<std::int32_t> t = On(device, targets), rad = On(device, radii);
    DeviceArray<float> vf(device), vw = On(device, std::vector<float>(weights.size(), 0.f)),
                       vb = On(device, std::vector<float>(bias.size(), 0.f));
    vf.Resize(features.size());
    DeviceArray<double> sums = On(device, std::vector<double>(2, 0.0));
    IdentityLossWorkspace ws(device);
    IdentityLoss(device, f.data(), count, t.data(), {dim, classes, w.data(), b.data(), vw.data(), vb.data()}, 0.01f,
                 vf.data(), sums.data(), &ws);
    DeviceArray<float> x = On(device, means), p = On(device, points), n = On(device, normals),
                       vm = On(device, std::vector<float>(means.size(), 0.f));
    DeviceArray<std::uint8_t> val = On(device, valid);
    PlaneLoss(device, x.data(), count, p.data(), n.data(), val.data(), 0.5f, vm.data(), sums.data() + 1);
    DeviceArray<float> m2 = On(device, v_means2d), accum = On(device, std::vector<float>(count, 0.f)),
                       counts = On(device, std::vector<float>(count, 0.f)), max_r = On(device, std::vector<float>(count, 1.5f));
    AccumulateScreenGradients(device, rad.data(), m2.data(), count, 64, 48, accum.data(), counts.data(), max_r.data());
    // Fused Adam over two groups with the gradients just computed.
    DeviceArray<float> mm = On(device, std::vector<float>(means.size(), 0.f)), mv = On(device, std::vector<float>(means.size(), 0.f));
    DeviceArray<float> wm = On(device, std::vector<float>(weights.size(), 0.f)), wv = On(device, std::vector<float>(weights.size(), 0.f));
    AdamGroup groups[2];
    groups[0] = {x.data(), mm.data(), mv.data(), vm.data(), count * 3, 1, 1, 1,
                 render::MakeAdamStep<float>(0.01f, 3), render::MakeAdamStep<float>(0.01f, 3)};
    groups[1] = {w.data(), wm.data(), wv.data(), vw.data(), classes * dim, dim, dim, 1,
                 render::MakeAdamStep<float>(0.02f, 3), render::MakeAdamStep<float>(0.005f, 3)};
    AdamGroups(device, groups, 2);
    const std::vector<double> s = sums.ToHost();
    r.ce = s[0];
    r.plane = s[1];
    r.v_features = vf.ToHost();
    r.v_w = vw.ToHost();
    r.v_b = vb.ToHost();
    r.v_means = vm.ToHost();
    r.accum = accum.ToHost();
    r.counts = counts.ToHost();
    r.max_radii = max_r.ToHost();
    r.param = x.ToHost();
    const std::vector<float> w_after = w.ToHost();
    r.param.insert(r.param.end(), w_after.begin(), w_after.end());
    return r;
  };
  const Result cpu = run(kCpu), cuda = run(kCuda);
  // Sums over 5000 rows in another order: 1e-5 relative covers float accumulation either way.
  EXPECT_NEAR(cpu.ce, cuda.ce, 1e-5 * cpu.ce);
  EXPECT_NEAR(cpu.plane, cuda.plane, 1e-5 * cpu.plane);
  // Per-row values: the same body, so only rounding of exp/log (1e-5 relative).
  EXPECT_LT(RelativeMaxError(cpu.v_features, cuda.v_features), 1e-5);
  EXPECT_LT(RelativeMaxError(cpu.v_means, cuda.v_means), 1e-6);
  // Classifier gradients are sums over 5000 rows (chunk-private sums vs block sums + atomics).
  EXPECT_LT(RelativeMaxError(cpu.v_w, cuda.v_w), 1e-4);
  EXPECT_LT(RelativeMaxError(cpu.v_b, cuda.v_b), 1e-4);
  EXPECT_LT(RelativeMaxError(cpu.accum, cuda.accum), 1e-6);
  EXPECT_EQ(cpu.counts, cuda.counts);
  EXPECT_EQ(cpu.max_radii, cuda.max_radii);
  // Adam divides by sqrt(v): elements whose gradient sums differ by rounding move by the rate
  // either way, so parameters agree to well within one step (0.02).
  EXPECT_LT(RelativeMaxError(cpu.param, cuda.param), 1e-3);
}

using testing::InputOf;

TEST(TrainingOpsParity, OneTrainerStepMatchesOnCpuAndCuda) {
  CCGS_REQUIRE_GPU();
  const auto scene = testing::MakeTestScene(64, 48, 3, 0.08f, 0.01f);
  OptimizerOptions o;
  o.iterations = 10;
  auto step = [&](const char* device) {
    OptimizerOptions d = o;
    d.device = device;
    Trainer t(d, InputOf(scene));
    t.Step();
    return std::make_pair(t.losses(), t.state().field);
  };
  const auto [l_cpu, f_cpu] = step("cpu");
  const auto [l_cuda, f_cuda] = step("cuda");
  // Losses of the same render: the rasterisers agree to ~1e-5 (rasterizer parity tests).
  EXPECT_NEAR(l_cpu.l1, l_cuda.l1, 1e-4 * l_cpu.l1);
  EXPECT_NEAR(l_cpu.ssim, l_cuda.ssim, 1e-4);
  EXPECT_NEAR(l_cpu.l2d, l_cuda.l2d, 1e-4 * l_cpu.l2d);
  EXPECT_NEAR(l_cpu.l3d, l_cuda.l3d, 1e-4 * l_cpu.l3d);
  EXPECT_NEAR(l_cpu.plane, l_cuda.plane, 1e-4 * l_cpu.plane + 1e-9);
  // After one Adam step every parameter moved by at most its rate; the two back ends agree to a
  // small fraction of that (Adam normalises gradients, so rounding-level gradient differences can
  // change a step's size only where the gradient is near zero).
  EXPECT_LT(RelativeMaxError(f_cpu.means, f_cuda.means), 1e-4);
  EXPECT_LT(RelativeMaxError(f_cpu.sh, f_cuda.sh), 1e-3);
  EXPECT_LT(RelativeMaxError(f_cpu.identity, f_cuda.identity), 1e-3);
  EXPECT_LT(RelativeMaxError(f_cpu.opacity_logits, f_cuda.opacity_logits), 1e-3);
}

TEST(TrainingOpsParity, SteadyStateCudaStepsAllocateNothing) {
  CCGS_REQUIRE_GPU();
  const auto scene = testing::MakeTestScene(64, 48, 3, 0.08f, 0.01f);
  OptimizerOptions o;
  o.device = "cuda";
  o.iterations = 1000;  // schedules of a longer run: no densification or refit in the steps below
  o.densify_from = o.densify_until = 0;
  Trainer t(o, InputOf(scene));
  for (int i = 0; i < 3; ++i) t.Step();  // every view size and buffer seen once
  (void)t.losses();
  render::ResetCudaPeakBytes();
  const std::int64_t held = render::CudaBytesInUse();
  for (int i = 0; i < 6; ++i) t.Step();
  (void)t.losses();
  EXPECT_EQ(render::CudaBytesInUse(), held);
  EXPECT_EQ(render::CudaPeakBytes(), held);  // not even a temporary allocation
  EXPECT_GT(held, 0);
}

TEST(TrainingOpsParity, ShortFitWithDensificationReachesTheSameQualityOnCpuAndCuda) {
  CCGS_REQUIRE_GPU();
  const auto scene = testing::MakeTestScene(64, 48, 6, 0.08f, 0.01f);
  OptimizerOptions o;
  o.iterations = 300;
  o.max_gaussians = 6000;
  auto fit = [&](const char* device) {
    OptimizerOptions d = o;
    d.device = device;
    Trainer t(d, InputOf(scene));
    for (int i = 0; i < o.iterations; ++i) t.Step();
    // PSNR over the training views rendered on the CPU from the final field.
    const sdk::GaussianField field = t.Field();
    double psnr = 0;
    render::ForwardState state;
    for (const sdk::Frame& frame : scene.frames) {
      std::vector<float> color(frame.rgb.pixels.size());
      render::RenderOutputs out;
      out.color = color.data();
      render::Forward(core::Device{}, render::RenderCamera::FromSdk(frame.camera), render::ViewOf(field), {}, out,
                      &state);
      const sdk::Image<float> target = eval::ToFloatImage(frame.rgb);
      psnr += eval::Psnr({frame.rgb.width, frame.rgb.height, 3, color.data()}, target) / scene.frames.size();
    }
    return std::make_tuple(psnr, t.gaussian_count(), t.densify_totals().cloned + t.densify_totals().split);
  };
  const auto [psnr_cpu, n_cpu, grown_cpu] = fit("cpu");
  const auto [psnr_cuda, n_cuda, grown_cuda] = fit("cuda");
  EXPECT_GT(grown_cpu, 0);
  EXPECT_GT(grown_cuda, 0);
  // Densification decisions near the threshold can differ by rounding: counts within 5%.
  EXPECT_NEAR(static_cast<double>(n_cuda), static_cast<double>(n_cpu), 0.05 * n_cpu);
  // Same quality within noise. The fits reach ~44 dB, where the residual is tiny and two fits whose
  // densification diverged by rounding differ by a few per cent of MSE (measured on an H100: 44.22
  // vs 43.80 dB, 10% of MSE); 0.6 dB allows 15%.
  EXPECT_NEAR(psnr_cuda, psnr_cpu, 0.6) << "cpu " << psnr_cpu << " dB, cuda " << psnr_cuda << " dB";
  EXPECT_GT(psnr_cpu, 35.0);
  EXPECT_GT(psnr_cuda, 35.0);
}

}  // namespace
}  // namespace ccgs::optim
