#include "plugins/optimizer_ccgs/densify.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string_view>

#include "plugins/optimizer_ccgs/training_ops.h"

namespace ccgs::optim {
namespace {

// Four Gaussians: 0 small with a large gradient (clone), 1 large with a large gradient (split),
// 2 nearly transparent (prune), 3 quiet (kept as is). All lie on the plane z = 1, normal +z.
GaussianState MakeState() {
  GaussianState s;
  sdk::GaussianField& f = s.field;
  f.sh_degree = 1;
  f.identity_dim = 2;
  const float small = std::log(0.001f), large = std::log(0.2f);
  f.means = {0, 0, 1, 1, 0, 1, 2, 0, 1, 3, 0, 1};
  // Gaussian 1 is large in every axis, so its split samples leave the plane unless projected.
  f.log_scales = {small, small, small, large, large, large, small, small, small, small, small, small};
  f.rotations = {1, 0, 0, 0, 0.9f, 0.1f, 0.3f, 0.2f, 1, 0, 0, 0, 1, 0, 0, 0};
  f.opacity_logits = {2, 1.5f, -8, 1};
  f.sh.resize(4 * 4 * 3);
  for (std::size_t i = 0; i < f.sh.size(); ++i) f.sh[i] = 0.01f * i;
  f.identity = {1, 0, 0, 1, 0.5f, 0.5f, 0.2f, 0.8f};
  f.labels = {7, 8, 9, 7};
  s.ResetAuxiliary();
  s.targets = {0, 1, 2, 0};
  for (int i = 0; i < 4; ++i) {
    s.planes.points[i * 3 + 2] = 1.f;
    s.planes.normals[i * 3 + 2] = 1.f;
    s.planes.valid[i] = 1;
  }
  s.grad_accum = {0.01f, 0.02f, 0.f, 1e-5f};
  s.grad_count = {10, 10, 1, 10};
  s.m_means.m.assign(12, 0.5f);
  return s;
}

DensifyOptions Options(bool projection) {
  DensifyOptions o;
  o.grad_threshold = 2e-4;
  o.percent_dense = 0.01;
  o.extent = 1.0;  // clone below 0.01, split above
  o.split_projection = projection;
  return o;
}

TEST(Densify, ClonesSplitsPrunesAndChildrenInheritClassAndPlane) {
  GaussianState s = MakeState();
  std::mt19937_64 rng(3);
  const DensifyResult r = Densify(&s, Options(true), &rng);
  EXPECT_EQ(r.cloned, 1);
  EXPECT_EQ(r.split, 1);
  EXPECT_EQ(r.pruned, 1);
  s.CheckConsistent();
  // Kept: 0, 3, clone of 0, two children of 1 (parent 1 and pruned 2 removed).
  ASSERT_EQ(s.size(), 5);
  const std::vector<sdk::label_t> labels = {7, 7, 7, 8, 8};
  const std::vector<std::int32_t> targets = {0, 0, 0, 1, 1};
  EXPECT_EQ(s.field.labels, labels);
  EXPECT_EQ(s.targets, targets);
  // The clone is an exact copy of Gaussian 0 with fresh moments.
  for (int c = 0; c < 3; ++c) EXPECT_EQ(s.field.means[2 * 3 + c], s.field.means[c]);
  EXPECT_EQ(s.field.identity[4], 1.f);
  EXPECT_EQ(s.m_means.m[2 * 3], 0.f);
  EXPECT_EQ(s.m_means.m[0], 0.5f);
  for (int child : {3, 4}) {
    EXPECT_NEAR(s.field.means[child * 3 + 2], 1.f, 1e-6) << "split child " << child << " projected onto z = 1";
    EXPECT_NEAR(s.field.log_scales[child * 3], std::log(0.2f / 1.6f), 1e-6);
    EXPECT_TRUE(s.planes.valid[child]);
    EXPECT_EQ(s.planes.normals[child * 3 + 2], 1.f);
    EXPECT_EQ(s.field.identity[child * 2 + 1], 1.f) << "identity inherited";
    EXPECT_EQ(s.field.sh[child * 12 + 5], 0.01f * (12 + 5)) << "SH inherited";
  }
  EXPECT_NE(s.field.means[3 * 3], s.field.means[4 * 3]) << "children are sampled apart";
  for (float g : s.grad_accum) EXPECT_EQ(g, 0.f);
}

TEST(Densify, WithoutProjectionChildrenLeaveThePlane) {
  GaussianState s = MakeState();
  std::mt19937_64 rng(3);
  Densify(&s, Options(false), &rng);
  ASSERT_EQ(s.size(), 5);
  const double off = std::abs(s.field.means[3 * 3 + 2] - 1.f) + std::abs(s.field.means[4 * 3 + 2] - 1.f);
  EXPECT_GT(off, 0.01);
}

TEST(Densify, RespectsTheGaussianBudget) {
  GaussianState s = MakeState();
  DensifyOptions o = Options(true);
  o.max_gaussians = 5;  // room for one more: only the larger gradient (the split) goes ahead
  std::mt19937_64 rng(3);
  const DensifyResult r = Densify(&s, o, &rng);
  EXPECT_EQ(r.cloned, 0);
  EXPECT_EQ(r.split, 1);
  EXPECT_EQ(s.size(), 4);  // 4 + 2 children - parent - pruned
}

TEST(Densify, ThePlanMovedByRowGathersEqualsTheHostStep) {
  // What the CUDA trainer does: PlanDensify, then every array gathered row by row (GatherRows with
  // the plan's sources, zeros for added rows of zeroed arrays), the children's centres and scales
  // set (SetRows), statistics zeroed; the host carries only classes, planes and labels itself.
  GaussianState host = MakeState(), rows = MakeState();
  std::mt19937_64 rng_host(3), rng_rows(3);
  Densify(&host, Options(true), &rng_host);
  const DensifyPlan plan = PlanDensify(rows, Options(true), &rng_rows);
  const std::int64_t n = static_cast<std::int64_t>(plan.sources.size());
  GaussianState moved = rows;
  VisitArrays(moved, [&](const char*, auto& array, int stride, bool zeroed) {
    auto out = array;
    out.resize(n * stride);
    GatherRows(core::Device{}, array.data(), out.data(), stride * sizeof(array[0]), plan.sources.data(),
               plan.added.data(), zeroed, n);
    array = std::move(out);
  });
  const std::int64_t children = static_cast<std::int64_t>(plan.child_rows.size());
  SetRows(core::Device{}, plan.child_rows.data(), children, plan.child_means.data(), 3, moved.field.means.data());
  SetRows(core::Device{}, plan.child_rows.data(), children, plan.child_log_scales.data(), 3,
          moved.field.log_scales.data());
  moved.ResetStatistics();
  EXPECT_EQ(moved.field.means, host.field.means);
  EXPECT_EQ(moved.field.log_scales, host.field.log_scales);
  EXPECT_EQ(moved.field.sh, host.field.sh);
  EXPECT_EQ(moved.m_means.m, host.m_means.m);
  EXPECT_EQ(moved.targets, host.targets);
  EXPECT_EQ(moved.planes.valid, host.planes.valid);
  // The host side of that step: classes, planes and labels carried, everything else only resized.
  GaussianState partial = MakeState();
  ApplyDensifyPlan(plan, &partial, [](const char* name) { return std::string_view(name) == "targets"; });
  partial.CheckConsistent();
  EXPECT_EQ(partial.targets, host.targets);
  EXPECT_EQ(partial.size(), host.size());
}

TEST(Densify, OpacityResetCapsOpacityAndClearsMoments) {
  GaussianState s = MakeState();
  s.m_opacity.m.assign(4, 1.f);
  ResetOpacity(&s, 0.01f);
  const float cap = std::log(0.01f / 0.99f);
  EXPECT_NEAR(s.field.opacity_logits[0], cap, 1e-6);
  EXPECT_EQ(s.field.opacity_logits[2], -8.f);
  for (float m : s.m_opacity.m) EXPECT_EQ(m, 0.f);
}

}  // namespace
}  // namespace ccgs::optim
