#include "framework/eval/alignment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "framework/core/check.h"

namespace ccgs::eval {
namespace {

// Rotation of `angle` radians about the unit axis (x, y, z), row-major.
std::array<double, 9> AxisAngle(double x, double y, double z, double angle) {
  const double n = std::sqrt(x * x + y * y + z * z);
  x /= n, y /= n, z /= n;
  const double c = std::cos(angle), s = std::sin(angle), k = 1 - c;
  return {c + x * x * k,     x * y * k - z * s, x * z * k + y * s, y * x * k + z * s, c + y * y * k,
          y * z * k - x * s, z * x * k - y * s, z * y * k + x * s, c + z * z * k};
}

TEST(Alignment, UmeyamaRecoversAKnownSimilarityFromNoisyMatches) {
  Similarity truth;
  truth.scale = 2.7;
  truth.rotation = AxisAngle(0.3, -1, 0.5, 2.1);
  truth.translation = {1.5, -0.25, 4};
  std::mt19937 random(3);
  std::uniform_real_distribution<double> uniform(-3, 3);
  std::normal_distribution<double> noise(0, 1e-4);
  std::vector<double> source, target;
  for (int i = 0; i < 200; ++i) {
    const std::array<double, 3> x = {uniform(random), uniform(random), 0.3 * uniform(random)};
    const auto y = truth.Apply(x);
    source.insert(source.end(), x.begin(), x.end());
    for (double v : y) target.push_back(v + noise(random));
  }
  const SimilarityFit fit = FitSimilarity(source, target);
  EXPECT_EQ(fit.pairs, 200);
  EXPECT_NEAR(fit.transform.scale, truth.scale, 1e-4);
  for (int k = 0; k < 9; ++k) EXPECT_NEAR(fit.transform.rotation[k], truth.rotation[k], 1e-4) << k;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(fit.transform.translation[k], truth.translation[k], 1e-3) << k;
  EXPECT_LT(fit.rms, 3e-4);
  std::vector<float> points = {1, 2, 3};
  truth.ApplyInPlace(points);
  const auto expected = truth.Apply({1, 2, 3});
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(points[k], expected[k], 1e-5);
}

TEST(Alignment, TooFewOrCollinearPointsAreRefusedWithTheReason) {
  auto message = [](const std::vector<double>& a, const std::vector<double>& b) {
    try {
      FitSimilarity(a, b);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message({0, 0, 0, 1, 0, 0}, {0, 0, 0, 1, 0, 0}),
            "alignment: a similarity needs at least 3 matched points, got 2");
  EXPECT_EQ(message({0, 0, 0, 1, 0, 0, 2, 0, 0}, {0, 0, 0, 1, 1, 0, 2, 2, 0}),
            "alignment: the 3 source points are collinear or coincide (camera centres along one line?); a "
            "similarity is not determined");
  EXPECT_EQ(message({0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 0}), "alignment: 3 source points but 1 targets");
}

}  // namespace
}  // namespace ccgs::eval
