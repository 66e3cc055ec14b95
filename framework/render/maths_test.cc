// Tests of the shared per-element maths: Adam, quaternion rotation, SH, the symmetric 3x3
// eigen-solver, plane fitting, point-to-plane distance and the split projection.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <vector>

#include "framework/render/adam_impl.h"
#include "framework/render/plane_impl.h"
#include "framework/render/projection_impl.h"
#include "framework/render/sh_impl.h"

using namespace ccgs::render;

TEST(Adam, BiasCorrectionsArePowersOfBeta) {
  for (int step : {1, 2, 7, 100, 1001}) {
    const AdamStep<double> s = MakeAdamStep<double>(0.01, step, 0.9, 0.999, 1e-15);
    EXPECT_NEAR(s.bias_correction1, 1 - std::pow(0.9, step), 1e-14) << step;
    EXPECT_NEAR(s.bias_correction2, 1 - std::pow(0.999, step), 1e-14) << step;
  }
}

TEST(Adam, ConstantGradientMovesByTheLearningRateEachStep) {
  // With a constant gradient g, bias-corrected moments are exactly g and g^2, so every step
  // moves the parameter by lr * sign(g).
  double p = 1.0, m = 0, v = 0;
  const double lr = 0.05;
  for (int t = 1; t <= 20; ++t) AdamUpdate(MakeAdamStep<double>(lr, t), -3.0, &p, &m, &v);
  EXPECT_NEAR(p, 1.0 + 20 * lr, 1e-9);
}

TEST(Adam, MatchesTheTextbookRecurrence) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  double p = 0.3, m = 0, v = 0;
  double pr = 0.3, mr = 0, vr = 0;
  for (int t = 1; t <= 50; ++t) {
    const double grad = g(rng);
    AdamUpdate(MakeAdamStep<double>(1e-3, t, 0.9, 0.99, 1e-8), grad, &p, &m, &v);
    mr = 0.9 * mr + 0.1 * grad;
    vr = 0.99 * vr + 0.01 * grad * grad;
    pr -= 1e-3 * (mr / (1 - std::pow(0.9, t))) / (std::sqrt(vr / (1 - std::pow(0.99, t))) + 1e-8);
  }
  EXPECT_NEAR(p, pr, 1e-12);
  EXPECT_NEAR(m, mr, 1e-12);
  EXPECT_NEAR(v, vr, 1e-12);
}

TEST(Quaternion, RotationMatchesEigenAndIgnoresTheNorm) {
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 20; ++i) {
    const Vec4<double> q{n(rng), n(rng), n(rng), n(rng)};
    const Mat3<double> r = QuatToRotation(Vec4<double>{3 * q.w, 3 * q.x, 3 * q.y, 3 * q.z});
    const Eigen::Matrix3d e = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) EXPECT_NEAR(r.m[a][b], e(a, b), 1e-12);
  }
}

TEST(Quaternion, BackwardMatchesFiniteDifferences) {
  const Vec4<double> q{0.7, -0.2, 0.4, 0.3};
  Mat3<double> w;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) w.m[a][b] = std::sin(1.0 + 3 * a + b);
  const Vec4<double> g = QuatToRotationBackward(q, w);
  const double analytic[4] = {g.w, g.x, g.y, g.z};
  for (int k = 0; k < 4; ++k) {
    double qp[4] = {q.w, q.x, q.y, q.z}, qm[4] = {q.w, q.x, q.y, q.z};
    qp[k] += 1e-6;
    qm[k] -= 1e-6;
    const Mat3<double> rp = QuatToRotation(Vec4<double>{qp[0], qp[1], qp[2], qp[3]});
    const Mat3<double> rm = QuatToRotation(Vec4<double>{qm[0], qm[1], qm[2], qm[3]});
    double fd = 0;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) fd += w.m[a][b] * (rp.m[a][b] - rm.m[a][b]) / 2e-6;
    EXPECT_NEAR(analytic[k], fd, 1e-8) << k;
  }
}

TEST(SphericalHarmonics, DegreeZeroIsTheDcTermAndTheClampHolds) {
  const double coefs[3] = {1.0, -0.5, -4.0};
  double color[3];
  ShColor(0, coefs, Vec3<double>{0.3, -1.0, 2.0}, color);
  EXPECT_NEAR(color[0], 0.5 + kShC0 * 1.0, 1e-15);
  EXPECT_NEAR(color[1], 0.5 - kShC0 * 0.5, 1e-15);
  EXPECT_EQ(color[2], 0.0);  // 0.5 - 4 C0 < 0
}

TEST(SphericalHarmonics, BasisIsOrthonormalOnTheSphere) {
  // Monte Carlo over the sphere: integral of b_i b_j = delta_ij (4 pi normalisation).
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0.0, 1.0);
  const int samples = 200000;
  double gram[16][16] = {};
  for (int s = 0; s < samples; ++s) {
    Vec3<double> d{n(rng), n(rng), n(rng)};
    d = (1.0 / std::sqrt(Dot(d, d))) * d;
    double b[16];
    ShBasis(3, d, b, static_cast<Vec3<double>*>(nullptr));
    for (int i = 0; i < 16; ++i)
      for (int j = 0; j < 16; ++j) gram[i][j] += b[i] * b[j];
  }
  for (int i = 0; i < 16; ++i)
    for (int j = 0; j < 16; ++j) EXPECT_NEAR(gram[i][j] * 4 * M_PI / samples, i == j ? 1.0 : 0.0, 0.03) << i << "," << j;
}

TEST(SphericalHarmonics, BackwardMatchesFiniteDifferences) {
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0.0, 0.4);
  double coefs[48];
  for (double& c : coefs) c = n(rng);
  const Vec3<double> dir{0.4, -0.7, 1.3};
  const double v_color[3] = {0.3, -1.1, 0.7};
  double v_coefs[48];
  Vec3<double> v_dir{0, 0, 0};
  ShColorBackward(3, coefs, dir, v_color, v_coefs, &v_dir);
  auto loss = [&](const double* c, const Vec3<double>& d) {
    double col[3];
    ShColor(3, c, d, col);
    return v_color[0] * col[0] + v_color[1] * col[1] + v_color[2] * col[2];
  };
  for (int k = 0; k < 48; ++k) {
    double cp[48], cm[48];
    std::copy(coefs, coefs + 48, cp);
    std::copy(coefs, coefs + 48, cm);
    cp[k] += 1e-6;
    cm[k] -= 1e-6;
    EXPECT_NEAR(v_coefs[k], (loss(cp, dir) - loss(cm, dir)) / 2e-6, 1e-8) << k;
  }
  const double analytic[3] = {v_dir.x, v_dir.y, v_dir.z};
  for (int a = 0; a < 3; ++a) {
    double dp[3] = {dir.x, dir.y, dir.z}, dm[3] = {dir.x, dir.y, dir.z};
    dp[a] += 1e-6;
    dm[a] -= 1e-6;
    const double fd = (loss(coefs, Vec3<double>{dp[0], dp[1], dp[2]}) - loss(coefs, Vec3<double>{dm[0], dm[1], dm[2]})) / 2e-6;
    EXPECT_NEAR(analytic[a], fd, 1e-8) << a;
  }
}

TEST(SymmetricEigen3, MatchesEigenIncludingRepeatedEigenvalues) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Matrix3d a;
    if (trial % 5 == 0) {
      // Repeated eigenvalues: Q diag(2, 2, -1) Q^T.
      const Eigen::Matrix3d q = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
      a = q * Eigen::Vector3d(2, 2, -1).asDiagonal() * q.transpose();
    } else {
      const Eigen::Matrix3d b = Eigen::Matrix3d::NullaryExpr([&] { return n(rng); });
      a = b + b.transpose();
    }
    Mat3<double> m;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) m.m[r][c] = a(r, c);
    double values[3];
    Mat3<double> vectors;
    SymmetricEigen3(m, values, &vectors);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(a);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(values[i], solver.eigenvalues()(i), 1e-10);
      const Eigen::Vector3d v(vectors.m[0][i], vectors.m[1][i], vectors.m[2][i]);
      EXPECT_NEAR(v.norm(), 1.0, 1e-12);
      EXPECT_LT((a * v - values[i] * v).norm(), 1e-10);
    }
  }
}

TEST(PlaneFit, RecoversANoisyPlaneAndProjectsOntoIt) {
  std::mt19937 rng(6);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d normal = Eigen::Vector3d(0.3, -0.8, 0.5).normalized();
  const Eigen::Vector3d u = normal.unitOrthogonal(), w = normal.cross(u);
  const Eigen::Vector3d origin(1.0, 2.0, -0.5);
  std::vector<double> xyz;
  for (int i = 0; i < 10; ++i) {
    const Eigen::Vector3d p = origin + n(rng) * u + n(rng) * w + 0.001 * n(rng) * normal;
    xyz.insert(xyz.end(), {p.x(), p.y(), p.z()});
  }
  Plane<double> plane;
  ASSERT_TRUE(FitPlane(xyz.data(), static_cast<const std::int32_t*>(nullptr), 10, &plane));
  const Eigen::Vector3d fitted(plane.normal.x, plane.normal.y, plane.normal.z);
  EXPECT_GT(std::abs(fitted.dot(normal)), 0.9999);
  EXPECT_NEAR(fitted.norm(), 1.0, 1e-12);
  // A point 0.25 off the plane along its normal: distance 0.25 (up to sign), projection lands on it
  // and moves only along the normal.
  const Eigen::Vector3d x = origin + 0.7 * u + 0.25 * normal;
  const Vec3<double> xv{x.x(), x.y(), x.z()};
  const double d = PointPlaneDistance(plane, xv);
  EXPECT_NEAR(std::abs(d), 0.25, 2e-3);
  const Vec3<double> xp = ProjectOntoPlane(plane, xv);
  EXPECT_NEAR(PointPlaneDistance(plane, xp), 0.0, 1e-12);
  const Vec3<double> moved = xv - xp;
  EXPECT_NEAR(std::abs(Dot(moved, plane.normal)), std::sqrt(Dot(moved, moved)), 1e-12);
  EXPECT_NEAR(std::sqrt(Dot(moved, moved)), std::abs(d), 1e-12);
}

TEST(PlaneFit, UsesTheGivenIndicesAndRejectsDegenerateSets) {
  // Points 0..3 lie on z = 2; points 4.. are far off it and must be ignored through the indices.
  const std::vector<double> xyz = {0, 0, 2, 1, 0, 2, 0, 1, 2, 1, 1, 2, 5, 5, 9, -3, 4, -7};
  const std::int32_t idx[4] = {3, 0, 2, 1};
  Plane<double> plane;
  ASSERT_TRUE(FitPlane(xyz.data(), idx, 4, &plane));
  EXPECT_NEAR(std::abs(plane.normal.z), 1.0, 1e-12);
  EXPECT_NEAR(PointPlaneDistance(plane, Vec3<double>{7, -3, 2}), 0.0, 1e-12);
  EXPECT_FALSE(FitPlane(xyz.data(), idx, 2, &plane));  // too few points
  const std::vector<double> same = {1, 2, 3, 1, 2, 3, 1, 2, 3};
  EXPECT_FALSE(FitPlane(same.data(), static_cast<const std::int32_t*>(nullptr), 3, &plane));
}
