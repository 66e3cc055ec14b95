#include "framework/scene/sh_rotation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace ccgs::scene {
namespace {

// Colour contribution of degrees 1..3 for one channel.
double Evaluate(const std::vector<float>& coefficients, int channel, double x, double y, double z) {
  const auto basis = ShBasis123(x, y, z);
  double sum = 0;
  for (int k = 1; k < 16; ++k) sum += basis[k - 1] * coefficients[k * 3 + channel];
  return sum;
}

TEST(ShRotation, RotatedCoefficientsSeenFromRotatedDirectionMatch) {
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  const auto r = QuaternionToMatrix({normal(rng), normal(rng), normal(rng), normal(rng)});
  const ShRotation rotation(r, 3);
  std::vector<float> c(48);
  for (float& v : c) v = static_cast<float>(normal(rng));
  std::vector<float> turned = c;
  rotation.Apply(turned.data());
  for (int k = 0; k < 3; ++k) EXPECT_EQ(turned[k], c[k]) << "the DC term must not change";
  for (int trial = 0; trial < 20; ++trial) {
    double d[3] = {normal(rng), normal(rng), normal(rng)};
    const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (double& v : d) v /= len;
    const double rd[3] = {r[0] * d[0] + r[1] * d[1] + r[2] * d[2], r[3] * d[0] + r[4] * d[1] + r[5] * d[2],
                          r[6] * d[0] + r[7] * d[1] + r[8] * d[2]};
    for (int channel = 0; channel < 3; ++channel) {
      EXPECT_NEAR(Evaluate(turned, channel, rd[0], rd[1], rd[2]), Evaluate(c, channel, d[0], d[1], d[2]), 1e-4);
    }
  }
}

TEST(ShRotation, AxisFlipIsAnExactSignChange) {
  // 180 degrees about x: (x, y, z) -> (x, -y, -z). Each real SH basis function is then even or odd.
  const ShRotation rotation({1, 0, 0, 0, -1, 0, 0, 0, -1}, 3);
  const int expected_sign[15] = {-1, -1, 1, /*l=2*/ -1, 1, 1, -1, 1, /*l=3*/ -1, 1, -1, -1, 1, -1, 1};
  std::vector<float> c(48);
  for (int i = 0; i < 48; ++i) c[i] = 0.1f * static_cast<float>(i + 1);
  std::vector<float> turned = c;
  rotation.Apply(turned.data());
  for (int k = 1; k < 16; ++k) {
    for (int ch = 0; ch < 3; ++ch) EXPECT_EQ(turned[k * 3 + ch], expected_sign[k - 1] * c[k * 3 + ch]) << "k " << k;
  }
}

TEST(ShRotation, QuaternionProductComposesRotations) {
  const std::array<double, 4> a = {std::cos(0.3), std::sin(0.3), 0, 0}, b = {std::cos(0.2), 0, 0, std::sin(0.2)};
  const auto ab = QuaternionToMatrix(QuaternionMultiply(a, b));
  const auto ma = QuaternionToMatrix(a), mb = QuaternionToMatrix(b);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double v = 0;
      for (int k = 0; k < 3; ++k) v += ma[i * 3 + k] * mb[k * 3 + j];
      EXPECT_NEAR(ab[i * 3 + j], v, 1e-12);
    }
  }
}

}  // namespace
}  // namespace ccgs::scene
