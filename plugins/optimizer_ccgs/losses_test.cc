#include "plugins/optimizer_ccgs/losses.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "framework/core/check.h"
#include "plugins/optimizer_ccgs/optimizer_options.h"
#include "plugins/optimizer_ccgs/planes.h"

namespace ccgs::optim {
namespace {

std::vector<float> Random(std::size_t n, unsigned seed, float lo = 0.f, float hi = 1.f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(lo, hi);
  std::vector<float> v(n);
  for (float& x : v) x = u(rng);
  return v;
}

TEST(ImageLoss, GradientMatchesFiniteDifferences) {
  const int w = 12, h = 9;
  auto rendered = Random(w * h * 3, 1);
  const auto target = Random(w * h * 3, 2);
  std::vector<float> grad;
  const auto loss = ImageLossAndGradient({w, h, 3, rendered.data()}, {w, h, 3, target.data()}, 0.2, &grad);
  EXPECT_NEAR(loss.total, 0.8 * loss.l1 + 0.2 * (1 - loss.ssim), 1e-9);
  const float eps = 1e-3f;
  for (std::size_t i : {0ul, 5ul, 100ul, 201ul, rendered.size() - 1}) {
    const float keep = rendered[i];
    rendered[i] = keep + eps;
    const double up = ImageLossAndGradient({w, h, 3, rendered.data()}, {w, h, 3, target.data()}, 0.2, nullptr).total;
    rendered[i] = keep - eps;
    const double down = ImageLossAndGradient({w, h, 3, rendered.data()}, {w, h, 3, target.data()}, 0.2, nullptr).total;
    rendered[i] = keep;
    const double numeric = (up - down) / (2 * eps);
    EXPECT_NEAR(grad[i], numeric, 1e-5 + 2e-2 * std::abs(numeric)) << "element " << i;
  }
}

TEST(IdentityCrossEntropy, GradientsMatchFiniteDifferences) {
  const int d = 4, k = 3, count = 6;
  Classifier c;
  c.dim = d;
  c.classes = k;
  c.weights = Random(k * d, 3, -1.f, 1.f);
  c.bias = Random(k, 4, -0.5f, 0.5f);
  auto features = Random(count * d, 5, -1.f, 1.f);
  const std::vector<std::int32_t> targets = {0, 2, -1, 1, 1, 0};  // one ignored
  const double weight = 1.7;
  std::vector<float> v_features(count * d), v_w(k * d, 0.f), v_b(k, 0.f);
  std::int64_t counted = 0;
  const double loss = IdentityCrossEntropy(features.data(), count, targets.data(), c, weight, v_features.data(),
                                           v_w.data(), v_b.data(), &counted);
  EXPECT_EQ(counted, 5);
  EXPECT_GT(loss, 0);
  auto eval = [&] { return weight * IdentityCrossEntropy(features.data(), count, targets.data(), c, 1.0, nullptr, nullptr, nullptr); };
  const float eps = 1e-3f;
  auto check = [&](std::vector<float>& param, const std::vector<float>& grad, const char* what) {
    for (std::size_t i = 0; i < param.size(); ++i) {
      const float keep = param[i];
      param[i] = keep + eps;
      const double up = eval();
      param[i] = keep - eps;
      const double down = eval();
      param[i] = keep;
      EXPECT_NEAR(grad[i], (up - down) / (2 * eps), 2e-4) << what << " " << i;
    }
  };
  check(features, v_features, "feature");
  check(c.weights, v_w, "weight");
  check(c.bias, v_b, "bias");
  for (int j = 0; j < d; ++j) EXPECT_EQ(v_features[2 * d + j], 0.f) << "ignored sample gets no gradient";
}

TEST(IdentityCrossEntropy, PerfectClassifierHasSmallLoss) {
  Classifier c{2, 2, {10, 0, 0, 10}, {0, 0}};
  const std::vector<float> features = {1, 0, 0, 1};
  const std::vector<std::int32_t> right = {0, 1}, wrong = {1, 0};
  EXPECT_LT(IdentityCrossEntropy(features.data(), 2, right.data(), c, 1, nullptr, nullptr, nullptr), 1e-4);
  EXPECT_NEAR(IdentityCrossEntropy(features.data(), 2, wrong.data(), c, 1, nullptr, nullptr, nullptr), 10.0, 1e-3);
}

// Two classes on two planes that cross; each Gaussian's plane must come from its own class.
TEST(Planes, FitUsesSameClassNeighboursAndLossMatchesOffsets) {
  std::vector<float> means;
  std::vector<std::int32_t> classes;
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 8; ++j) {
      means.insert(means.end(), {0.1f * i, 0.1f * j, 0.f});  // class 0: plane z = 0
      classes.push_back(0);
      means.insert(means.end(), {0.1f * i, 0.f, 0.1f * j - 0.35f});  // class 1: plane y = 0
      classes.push_back(1);
    }
  const std::int64_t n = static_cast<std::int64_t>(classes.size());
  const LocalPlanes planes = FitLocalPlanes(means.data(), n, classes.data(), 10, -1);
  for (std::int64_t i = 0; i < n; ++i) {
    ASSERT_TRUE(planes.valid[i]);
    const int axis = classes[i] == 0 ? 2 : 1;
    EXPECT_NEAR(std::abs(planes.normals[i * 3 + axis]), 1.f, 1e-4) << "Gaussian " << i;
  }
  EXPECT_NEAR(PlaneLoss(means.data(), n, planes, 1.0, nullptr), 0.0, 1e-6);
  // Move every point off its plane by 0.02 along the normal: loss 0.02, gradient weight/n * normal.
  std::vector<float> moved = means;
  for (std::int64_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) moved[i * 3 + c] += 0.02f * planes.normals[i * 3 + c];
  }
  std::vector<float> grad(n * 3, 0.f);
  EXPECT_NEAR(PlaneLoss(moved.data(), n, planes, 10.0, grad.data()), 0.02, 1e-5);
  for (std::int64_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(grad[i * 3 + c], 10.0 / n * planes.normals[i * 3 + c], 1e-6);
  }
  // Finite differences at a generic point.
  std::vector<float> v(n * 3, 0.f);
  moved[5] += 0.013f;
  PlaneLoss(moved.data(), n, planes, 3.0, v.data());
  const float eps = 1e-3f;
  for (int c = 0; c < 3; ++c) {
    const float keep = moved[3 + c];
    moved[3 + c] = keep + eps;
    const double up = 3.0 * PlaneLoss(moved.data(), n, planes, 1.0, nullptr);
    moved[3 + c] = keep - eps;
    const double down = 3.0 * PlaneLoss(moved.data(), n, planes, 1.0, nullptr);
    moved[3 + c] = keep;
    EXPECT_NEAR(v[3 + c], (up - down) / (2 * eps), 1e-4);
  }
}

TEST(Planes, SkippedAndTinyClassesGetNoPlane) {
  std::vector<float> means = {0, 0, 0, 1, 0, 0, 0, 1, 0, 5, 5, 5, 6, 5, 5};
  std::vector<std::int32_t> classes = {0, 0, 0, 1, 1};
  const auto planes = FitLocalPlanes(means.data(), 5, classes.data(), 10, 0);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(planes.valid[i], 0) << i;
}

TEST(OptimizerOptions, DefaultsAreThePapersAndBadValuesNameTheFieldAndRange) {
  const OptimizerOptions d = OptimizerSchema().Parse({});
  EXPECT_DOUBLE_EQ(d.lambda_dssim, 0.2);
  EXPECT_DOUBLE_EQ(d.w_plane, 10);
  EXPECT_DOUBLE_EQ(d.w_2d, 1);
  EXPECT_DOUBLE_EQ(d.w_3d, 1);
  EXPECT_EQ(d.identity_dim, 16);
  EXPECT_EQ(d.plane_knn, 10);
  EXPECT_EQ(d.plane_refit_interval, 1000);
  EXPECT_EQ(d.Scaled(15000), d.iterations / 2);
  auto error = [](std::vector<std::pair<std::string, std::string>> pairs) {
    try {
      OptimizerSchema().Parse(pairs);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(error({{"w_plane", "-1"}}), "option 'w_plane' must be a number >= 0, got '-1'");
  // Neither wraps around int nor is narrowed: both name the key and the range.
  EXPECT_EQ(error({{"iterations", "99999999999"}}),
            "option 'iterations' must be an integer in [1, 10000000], got '99999999999'");
  EXPECT_EQ(error({{"iterations", "4294967301"}}),
            "option 'iterations' must be an integer in [1, 10000000], got '4294967301'");
  EXPECT_EQ(error({{"sh_degree", "4"}}), "option 'sh_degree' must be an integer in [0, 3], got '4'");
  EXPECT_EQ(error({{"lr_position_init", "0"}}), "option 'lr_position_init' must be a number > 0, got '0'");
  EXPECT_EQ(error({{"min_opacity", "1"}}), "option 'min_opacity' must be a number in [0, 1), got '1'");
  EXPECT_EQ(error({{"w_2d", "nan"}}), "option 'w_2d' must be a number >= 0, got 'nan'");
  const OptimizerOptions s = OptimizerSchema().Parse(
      {{"plane_regularization", "false"}, {"split_projection", "off"}, {"iterations", "300"}});
  EXPECT_FALSE(s.plane_regularization);
  EXPECT_FALSE(s.split_projection);
  EXPECT_EQ(s.Scaled(1000), 10);
  EXPECT_EQ(s.PlaneRefitInterval(), 50);
  EXPECT_EQ(s.DensificationInterval(), 10);
  OptimizerOptions crossed;
  crossed.densify_from = 2000;
  crossed.densify_until = 1000;
  try {
    crossed.Check();
    FAIL() << "densify_from > densify_until accepted";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "optimizer options 'densify_from' (2000) and 'densify_until' (1000) must satisfy from <= until");
  }
  OptimizerOptions coded;
  coded.identity_dim = 65;
  try {
    coded.Check();
    FAIL() << "identity_dim 65 accepted";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "option 'identity_dim' must be an integer in [1, 64], got '65'");
  }
}

}  // namespace
}  // namespace ccgs::optim
