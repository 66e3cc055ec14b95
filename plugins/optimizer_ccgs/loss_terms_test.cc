// The loss terms: the refactored trainer reproduces the figures of the loop that hard-coded each
// term, the terms' own contract (names, weights, channels, option checks), and the depth loss.
#include "plugins/optimizer_ccgs/loss_terms.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <string>

#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "framework/render/random_scene.h"
#include "framework/render/rasterizer_cpu.h"
#include "plugins/optimizer_ccgs/parity_test_support.h"
#include "plugins/optimizer_ccgs/test_scene.h"
#include "plugins/optimizer_ccgs/trainer.h"

namespace ccgs::optim {
namespace {

using testing::On;
using testing::RandomFloats;
using testing::RelativeMaxError;

using testing::InputOf;

// Per iteration: total, L_img, L1, SSIM, L_2d, L_3d, L_plane, written by the trainer before its
// terms moved behind LossTerm (each term computed inline in Trainer::Step), on one thread, on the
// scene and options of Terms.ReproduceThePreRefactorFigures. On one thread every sum runs in one
// order, so the figures repeat to the last bit; with more threads the order of the chunk sums
// varies and Adam (which divides by the gradient's size) carries that rounding into the state
// from iteration 3 on (~1e-5 relative by iteration 12).
constexpr double kReference[12][7] = {
    {0.31193071659684202, 0.095735111345148963, 0.066217075610281118, 0.78619274571537967, 0.069602953915321619, 0.0013682142430479871, 0.014522443709332341},
    {0.35110055232457371, 0.1416730738305616, 0.093236552535915201, 0.66458084099085279, 0.063195577883130974, 0.0013851179213088471, 0.014484678268957232},
    {0.28018306641075885, 0.09730118565752896, 0.067712786745008385, 0.78434521869238882, 0.037142581151005022, 0.0012405105574725894, 0.014449878904475227},
    {0.27141986193756251, 0.076970810217265456, 0.054252954573603344, 0.8321577672080861, 0.049080810806573817, 0.0011914157980936579, 0.014417682511562956},
    {0.30862619747654668, 0.1179773016646375, 0.077065271849714914, 0.71837457907567215, 0.045652406460744421, 0.0011178576013844577, 0.014387863174978031},
    {0.24733966350429756, 0.077116877281042343, 0.053463503218614886, 0.82826962646924784, 0.025574278676024364, 0.0010457917422445461, 0.014360271580498636},
    {0.23892996490944324, 0.071071738508387675, 0.048946780783282726, 0.84042843059119254, 0.023396767856859325, 0.0011138897196815377, 0.01433475688245147},
    {0.27724314204480771, 0.097878609805587768, 0.062625837433135725, 0.76111030070460406, 0.035278046467265463, 0.00097555838277912704, 0.014311092738917534},
    {0.22799431982128729, 0.051724329526277465, 0.036602015253221099, 0.88778641338149711, 0.032433936777563892, 0.00094439126344695982, 0.014289166225399897},
    {0.22112784678850242, 0.047728029893116197, 0.033715167148588486, 0.89622051912877299, 0.029839315163136756, 0.000871974090086951, 0.014268852764216251},
    {0.1297322225900874, 0.094553467877894759, 0.056075470275391129, 0.75153454171209078, 0.032506844422751945, 0.00087975642172750663, 0.00017921538677132082},
    {0.092329010681955828, 0.064202204434421026, 0.039614824568157521, 0.83744827610052497, 0.025374266221209568, 0.00087959936005972846, 0.00018729406662655078},
};

// One thread for the scope (the thread count the process had before comes back after).
struct OneThread {
  int before = core::ThreadCount();
  OneThread() { core::SetThreadCount(1); }
  ~OneThread() { core::SetThreadCount(before); }
};

TEST(Terms, ReproduceThePreRefactorFigures) {
  const OneThread serial;
  const auto scene = testing::MakeTestScene(40, 30, 3, 0.12f, 0.02f);
  OptimizerOptions o;
  o.iterations = 60;  // densifies at iteration 10
  o.l3d_samples = 200;
  Trainer t(o, InputOf(scene));
  for (int i = 0; i < 12; ++i) {
    t.Step();
    const IterationLosses& l = t.losses();
    const double* r = kReference[i];
    // Iterations 1 and 2 are the initial field and one update from it; later ones pass through
    // densification and a plane refit, where a compiler's other contractions could round differently.
    const double tol = i < 2 ? 1e-12 : 1e-9;
    const double got[7] = {l.total, l.image, l.l1, l.ssim, l.l2d, l.l3d, l.plane};
    const char* names[7] = {"total", "image", "l1", "ssim", "l2d", "l3d", "plane"};
    for (int k = 0; k < 7; ++k) EXPECT_NEAR(got[k], r[k], tol * std::abs(r[k])) << names[k] << " at iteration " << i + 1;
    // The same figures by term name, and the total as the weighted sum of the terms.
    EXPECT_EQ(l.Of("image"), l.image);
    EXPECT_EQ(l.Of("l2d"), l.l2d);
    EXPECT_EQ(l.Of("l3d"), l.l3d);
    EXPECT_EQ(l.Of("plane"), l.plane);
    EXPECT_EQ(l.Of("l1"), l.l1);
    EXPECT_DOUBLE_EQ(l.total, l.image + o.w_plane * l.plane + o.w_2d * l.l2d + o.w_3d * l.l3d);
  }
}

std::vector<std::string> Names(const std::vector<std::unique_ptr<LossTerm>>& terms) {
  std::vector<std::string> names;
  for (const auto& t : terms) names.push_back(t->name());
  return names;
}

TEST(Terms, TheListFollowsTheOptions) {
  const auto scene = testing::MakeTestScene(32, 24, 2, 0.15f, 0.0f);
  OptimizerOptions o;
  auto terms = BuildLossTerms(o, InputOf(scene), core::Device{});
  EXPECT_EQ(Names(terms), (std::vector<std::string>{"image", "plane", "l2d", "l3d"}));
  EXPECT_EQ(terms[0]->space(), GradientSpace::kImage);
  EXPECT_EQ(terms[1]->space(), GradientSpace::kGaussian);
  EXPECT_EQ(terms[1]->weight(), 10.0);
  EXPECT_EQ(terms[2]->space(), GradientSpace::kImage);
  EXPECT_TRUE(terms[2]->channels().features);
  EXPECT_EQ(terms[3]->space(), GradientSpace::kGaussian);
  o.plane_regularization = false;
  o.w_3d = 0;
  EXPECT_EQ(Names(BuildLossTerms(o, InputOf(scene), core::Device{})), (std::vector<std::string>{"image", "l2d"}));
  sdk::OptimizationInput no_masks = InputOf(scene);
  no_masks.masks = {};
  EXPECT_EQ(Names(BuildLossTerms(o, no_masks, core::Device{})), (std::vector<std::string>{"image"}));
}

TEST(Terms, TheSummaryNamesEveryTerm) {
  const auto scene = testing::MakeTestScene(32, 24, 2, 0.15f, 0.0f);
  OptimizerOptions o;
  o.iterations = 3;
  sdk::GaussianField field;
  sdk::StageSummary summary;
  RunOptimization(o, InputOf(scene), {}, &field, &summary);
  std::map<std::string, double> figures(summary.figures.begin(), summary.figures.end());
  for (const char* key : {"loss_total", "loss_image", "loss_l1", "loss_l2d", "loss_l3d", "loss_plane", "ssim_train"})
    EXPECT_TRUE(figures.count(key)) << key;
  EXPECT_GT(figures["loss_image"], 0);
  EXPECT_NEAR(figures["loss_total"],
              figures["loss_image"] + 10 * figures["loss_plane"] + figures["loss_l2d"] + figures["loss_l3d"], 1e-12);
}

TEST(DepthLoss, ANegativeWeightIsAnErrorNamingTheOption) {
  OptimizerOptions o;
  o.depth_weight = -0.5;
  try {
    o.Check();
    FAIL() << "a negative depth_weight was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("depth_weight"), std::string::npos) << e.what();
  }
  EXPECT_THROW(OptimizerSchema().Parse({{"depth_weight", "-1"}}), std::exception);
  EXPECT_EQ(OptimizerSchema().Parse({{"depth_weight", "0.25"}}).depth_weight, 0.25);
  EXPECT_EQ(OptimizerOptions{}.depth_weight, 0.0);  // off unless asked for, as in the paper
}

// The depth term of a double-precision render: its sum over the pixels with depth, and through
// DepthLossAt's gradients and the rasteriser's backward, its gradient w.r.t. every parameter.
struct DepthFixture {
  render::RenderCamera camera;
  std::vector<float> target;
  std::int64_t valid = 0;

  DepthFixture() {
    const double eye[3] = {0, 0, 0}, at[3] = {0, 0, 1};
    camera = render::RenderCamera::FromSdk(render::LookAtCamera(24, 18, 20.0, eye, at));
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    target.resize(static_cast<std::size_t>(camera.width) * camera.height);
    for (float& z : target) {
      z = u(rng) < 0.25f ? 0.f : 2.f + 3.f * u(rng);  // a quarter of the pixels have no depth
      valid += z > 0 ? 1 : 0;
    }
  }
  // The mean loss; with `grads`, its gradient w.r.t. the parameters.
  double Loss(const render::SceneBuffers<double>& scene, render::GaussianGradientsT<double>* grads) const {
    const std::size_t pixels = target.size();
    std::vector<double> depth(pixels), alpha(pixels), v_depth(pixels), v_alpha(pixels);
    render::RenderOutputsT<double> out;
    out.depth = depth.data();
    out.alpha = alpha.data();
    render::ForwardStateT<double> state;
    render::CheckForwardInputs(camera, scene.View(), render::RenderOptions{});
    render::ForwardCpu(camera, scene.View(), render::RenderOptions{}, out, &state);
    const double scale = 1.0 / static_cast<double>(valid);
    double sum = 0;
    for (std::size_t i = 0; i < pixels; ++i)
      sum += DepthLossAt<double>(static_cast<std::int64_t>(i), depth.data(), alpha.data(), target.data(), scale,
                                 v_depth.data(), v_alpha.data());
    if (grads) {
      render::OutputGradientsT<double> og;
      og.v_depth = v_depth.data();
      og.v_alpha = v_alpha.data();
      render::BackwardCpu(scene.View(), state, og, *grads);
    }
    return sum * scale;
  }
};

TEST(DepthLoss, GradientMatchesFiniteDifferences) {
  const DepthFixture fx;
  render::SceneBuffers<double> scene =
      render::RandomScene<double>(fx.camera, 14, 0, 0, 5, 2.0, 5.0, 4.0);
  std::vector<double> g_means(scene.means.size()), g_scales(scene.log_scales.size()), g_quats(scene.quats.size()),
      g_opacity(scene.opacity_logits.size()), g_sh(scene.sh.size()), g_means2d(scene.count * 2);
  render::GaussianGradientsT<double> grads{g_means.data(), g_scales.data(), g_quats.data(), g_opacity.data(),
                                           g_sh.data(),    nullptr,         g_means2d.data()};
  const double loss = fx.Loss(scene, &grads);
  ASSERT_GT(loss, 0.1);  // targets 2..5 m against a sparse render: far from zero
  auto check = [&](const char* name, std::vector<double>* param, const std::vector<double>& analytic) {
    const double eps = 1e-6;
    double largest = 0, worst = 0;
    for (std::size_t k = 0; k < param->size(); ++k) {
      const double keep = (*param)[k];
      (*param)[k] = keep + eps;
      const double up = fx.Loss(scene, nullptr);
      (*param)[k] = keep - eps;
      const double down = fx.Loss(scene, nullptr);
      (*param)[k] = keep;
      const double numeric = (up - down) / (2 * eps);
      largest = std::max(largest, std::abs(analytic[k]));
      worst = std::max(worst, std::abs(numeric - analytic[k]));
    }
    EXPECT_GT(largest, 1e-3) << name << ": the depth loss does not reach it";
    EXPECT_LT(worst, 1e-5 + 1e-4 * largest) << name << " (largest gradient " << largest << ")";
  };
  check("means", &scene.means, g_means);
  check("log_scales", &scene.log_scales, g_scales);
  check("opacity_logits", &scene.opacity_logits, g_opacity);
  check("quats", &scene.quats, g_quats);
  for (double g : g_sh) EXPECT_EQ(g, 0.0);  // depth does not see colour
}

TEST(DepthLoss, PixelsWithoutDepthCountForNothing) {
  const std::vector<float> target = {0.f, 2.f, -1.f, 3.f};
  const std::vector<float> depth = {1.f, 1.f, 1.f, 0.5f}, alpha = {0.5f, 0.5f, 0.5f, 0.001f};
  std::vector<float> v_depth(4, 9.f), v_alpha(4, 9.f);
  float sum = 0;
  for (int i = 0; i < 4; ++i) sum += DepthLossAt(i, depth.data(), alpha.data(), target.data(), 0.5f, v_depth.data(), v_alpha.data());
  // Pixel 1: D = 2, on target. Pixel 3: alpha below the floor, D = 0.5 / 0.01 = 50 > 3.
  EXPECT_FLOAT_EQ(sum, 47.f);
  EXPECT_EQ(v_depth[0], 0.f);
  EXPECT_EQ(v_alpha[2], 0.f);
  EXPECT_EQ(v_depth[1], 0.f);
  EXPECT_FLOAT_EQ(v_depth[3], 0.5f / kMinDepthAlpha);
  EXPECT_EQ(v_alpha[3], 0.f);  // floored: alpha no longer moves D
}

TEST(DepthLoss, TrainingWithItBringsTheRenderedDepthToTheFrames) {
  const auto scene = testing::MakeTestScene(40, 30, 3, 0.12f, 0.05f);
  OptimizerOptions o;
  o.iterations = 60;
  o.depth_weight = 0.5;
  const auto terms = BuildLossTerms(o, InputOf(scene), core::Device{});
  EXPECT_EQ(Names(terms).back(), "depth");
  EXPECT_TRUE(terms.back()->channels().depth);
  EXPECT_EQ(terms.back()->weight(), 0.5);
  Trainer t(o, InputOf(scene));
  t.Step();
  const double first = t.losses().Of("depth");
  EXPECT_GT(first, 0);
  double late = 0;
  for (int i = 1; i < o.iterations; ++i) {
    t.Step();
    if (i >= o.iterations - 3) late += t.losses().Of("depth") / 3;  // the last pass over the views
  }
  EXPECT_LT(late, 0.7 * first) << "first " << first;
  const IterationLosses& l = t.losses();
  EXPECT_NEAR(l.total, l.image + o.w_plane * l.plane + l.l2d + l.l3d + 0.5 * l.Of("depth"), 1e-12);
  // Frames without depth: no depth term, and the same figures as without the option.
  sdk::OptimizationInput no_depth = InputOf(scene);
  std::vector<sdk::Frame> frames = scene.frames;
  for (sdk::Frame& f : frames) f.depth = {};
  no_depth.frames = frames;
  EXPECT_EQ(Names(BuildLossTerms(o, no_depth, core::Device{})).back(), "l3d");
}





// Every term of the list (L_img, L_plane, L_2d, L_3d, depth) through LossTerm::Accumulate on the
// same step on both back ends.
TEST(TermsParity, EveryTermMatchesOnCpuAndCuda) {
  CCGS_REQUIRE_GPU();
  const auto scene = testing::MakeTestScene(48, 36, 2, 0.12f, 0.02f);
  OptimizerOptions o;
  o.depth_weight = 0.3;
  o.l3d_samples = 300;
  const int w = 48, h = 36, d = 16, k = 4, n = 2000;
  const std::size_t pixels = static_cast<std::size_t>(w) * h;
  const std::vector<float> color = RandomFloats(pixels * 3, 0, 1, 1), features = RandomFloats(pixels * d, -1, 1, 2);
  std::vector<float> alpha = RandomFloats(pixels, 0, 1, 3), depth = RandomFloats(pixels, 0, 4, 4);
  for (std::size_t p = 0; p < pixels; ++p) depth[p] *= alpha[p];
  std::vector<std::int32_t> classes(pixels);
  for (std::size_t p = 0; p < pixels; ++p) classes[p] = p % 7 == 0 ? -1 : static_cast<std::int32_t>(p % k);
  const std::vector<float> means = RandomFloats(n * 3, -2, 2, 5), points = RandomFloats(n * 3, -2, 2, 6),
                           identity = RandomFloats(n * d, -1, 1, 7), weights = RandomFloats(k * d, -0.5, 0.5, 8),
                           bias = RandomFloats(k, -0.1, 0.1, 9);
  std::vector<float> normals(n * 3, 0.f);
  for (int i = 0; i < n; ++i) normals[i * 3 + (i % 3)] = 1.f;
  std::vector<std::uint8_t> valid(n);
  std::vector<std::int32_t> targets(n), candidates;
  for (int i = 0; i < n; ++i) {
    valid[i] = i % 4 != 0;
    targets[i] = i % 5 == 0 ? -1 : i % k;
    if (targets[i] >= 0) candidates.push_back(i);
  }
  struct Result {
    std::vector<double> sums;
    std::vector<float> v_color, v_features, v_depth, v_alpha, v_means, v_identity, v_w, v_b;
  };
  auto run = [&](core::Device device) {
    auto terms = BuildLossTerms(o, InputOf(scene), device);
    EXPECT_EQ(Names(terms), (std::vector<std::string>{"image", "plane", "l2d", "l3d", "depth"}));
    auto c = On(device, color), f = On(device, features), z = On(device, depth), a = On(device, alpha);
    auto rgb = On(device, scene.frames[1].rgb.pixels);
    auto cls = On(device, classes), tg = On(device, targets), cand = On(device, candidates);
    auto x = On(device, means), pp = On(device, points), pn = On(device, normals), id = On(device, identity);
    auto pv = On(device, valid);
    auto cw = On(device, weights), cb = On(device, bias);
    auto zeros = [&](std::size_t size) { return On(device, std::vector<float>(size, 0.f)); };
    auto vc = zeros(pixels * 3), vf = zeros(pixels * d), vz = zeros(pixels), va = zeros(pixels), vm = zeros(n * 3),
         vi = zeros(n * d), vw = zeros(k * d), vb = zeros(k);
    int slots = 0;
    for (const auto& t : terms) slots += t->sum_count();
    auto sums = On(device, std::vector<double>(slots, 0.0));
    IdentityLossWorkspace workspace(device);
    LossStep step;
    step.device = device;
    step.view = 1;
    step.iteration = 3;
    step.seed = 9;
    step.width = w;
    step.height = h;
    step.feature_dim = d;
    step.color = c.data();
    step.features = f.data();
    step.depth = z.data();
    step.alpha = a.data();
    step.target_rgb = rgb.data();
    step.classes = cls.data();
    step.labelled_pixels = std::count_if(classes.begin(), classes.end(), [](std::int32_t v) { return v >= 0; });
    step.v_color = vc.data();
    step.v_features = vf.data();
    step.v_depth = vz.data();
    step.v_alpha = va.data();
    step.count = n;
    step.means = x.data();
    step.identity = id.data();
    step.targets = tg.data();
    step.candidates = cand.data();
    step.candidate_count = static_cast<std::int64_t>(candidates.size());
    step.plane_points = pp.data();
    step.plane_normals = pn.data();
    step.plane_valid = pv.data();
    step.plane_count = std::count(valid.begin(), valid.end(), 1);
    step.v_means = vm.data();
    step.v_identity = vi.data();
    step.classifier = {d, k, cw.data(), cb.data(), vw.data(), vb.data()};
    step.identity_workspace = &workspace;
    int offset = 0;
    for (const auto& t : terms) {
      const double normaliser = t->Normaliser(step);
      EXPECT_GT(normaliser, 0) << t->name();
      t->Accumulate(step, static_cast<float>(t->weight() / normaliser), sums.data() + offset);
      offset += t->sum_count();
    }
    return Result{sums.ToHost(), vc.ToHost(), vf.ToHost(), vz.ToHost(), va.ToHost(), vm.ToHost(),
                  vi.ToHost(),   vw.ToHost(), vb.ToHost()};
  };
  const Result cpu = run(core::Device{}), cuda = run(core::Device{core::DeviceType::kCuda, 0});
  ASSERT_EQ(cpu.sums.size(), cuda.sums.size());
  // Sums of thousands of terms in another order (threads vs warps): 1e-5 relative.
  for (std::size_t s = 0; s < cpu.sums.size(); ++s)
    EXPECT_NEAR(cpu.sums[s], cuda.sums[s], 1e-5 * std::abs(cpu.sums[s]) + 1e-9) << "sum " << s;
  // Per-element gradients from the same bodies (the image loss's blur and exp/log round apart).
  EXPECT_LT(RelativeMaxError(cpu.v_color, cuda.v_color), 1e-4);
  EXPECT_LT(RelativeMaxError(cpu.v_features, cuda.v_features), 1e-5);
  EXPECT_LT(RelativeMaxError(cpu.v_depth, cuda.v_depth), 1e-6);
  EXPECT_LT(RelativeMaxError(cpu.v_alpha, cuda.v_alpha), 1e-6);
  EXPECT_LT(RelativeMaxError(cpu.v_means, cuda.v_means), 1e-6);
  // L_3d scatters repeated rows with atomics, and the classifier's gradients are sums over rows.
  EXPECT_LT(RelativeMaxError(cpu.v_identity, cuda.v_identity), 1e-5);
  EXPECT_LT(RelativeMaxError(cpu.v_w, cuda.v_w), 1e-4);
  EXPECT_LT(RelativeMaxError(cpu.v_b, cuda.v_b), 1e-4);
}

}  // namespace
}  // namespace ccgs::optim
