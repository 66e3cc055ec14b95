#include "plugins/optimizer_ccgs/trainer.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "framework/core/check.h"
#include "framework/eval/field_metrics.h"
#include "plugins/optimizer_ccgs/initialize.h"
#include "plugins/optimizer_ccgs/test_scene.h"
#include "tests/support/field_expectations.h"

namespace ccgs::optim {
namespace {

using testing::InputOf;

OptimizerOptions SmallRun(int iterations) {
  OptimizerOptions o;
  o.iterations = iterations;
  o.progress_interval = 10;
  return o;
}

TEST(Trainer, ShortFitReducesLossesAndKeepsClasses) {
  const auto scene = testing::MakeTestScene(48, 36, 6, 0.1f, 0.01f);
  OptimizerOptions options = SmallRun(150);
  options.max_gaussians = 3000;
  Trainer trainer(options, InputOf(scene));
  trainer.Step();
  const IterationLosses first = trainer.losses();
  double l1_late = 0, l2d_late = 0;
  for (int i = 1; i < options.iterations; ++i) {
    trainer.Step();
    if (i >= options.iterations - 6) {  // one pass over the six views
      l1_late += trainer.losses().l1 / 6;
      l2d_late += trainer.losses().l2d / 6;
    }
  }
  EXPECT_EQ(trainer.iteration(), options.iterations);
  // The stated factors: L1 at least halves, L_2d at least halves.
  EXPECT_LT(l1_late, 0.5 * first.l1) << "first " << first.l1;
  EXPECT_LT(l2d_late, 0.5 * first.l2d) << "first " << first.l2d;
  const sdk::GaussianField field = trainer.Field();
  ASSERT_EQ(field.size(), static_cast<std::size_t>(trainer.gaussian_count()));
  EXPECT_EQ(field.class_labels, (std::vector<sdk::label_t>{1, 2, 3}));
  EXPECT_EQ(field.classifier_weights.size(), 3u * 16u);
  EXPECT_GT(trainer.densify_totals().cloned + trainer.densify_totals().split, 0);
  // Labels from the classifier agree with the cloud's classes for nearly every Gaussian.
  std::int64_t agree = 0;
  for (std::size_t i = 0; i < field.size(); ++i) {
    agree += field.labels[i] == trainer.classes()[trainer.state().targets[i]] ? 1 : 0;
  }
  EXPECT_GT(static_cast<double>(agree) / field.size(), 0.95);
}

TEST(Trainer, PlaneRegularisationFlattensNoisyPlanes) {
  // A noisy cloud: with L_plane the centres end nearer their planes than without.
  const auto scene = testing::MakeTestScene(48, 36, 4, 0.1f, 0.03f);
  auto spread = [&](bool planes) {
    OptimizerOptions o = SmallRun(100);
    o.plane_regularization = planes;
    // Positions must be able to move by the noise within the run (3DGS's rate barely moves them).
    o.lr_position_init = o.lr_position_final = 2e-3;
    o.densify_until = 0;  // no densification: compare the same Gaussians
    o.densify_from = 0;
    Trainer t(o, InputOf(scene));
    for (int i = 0; i < o.iterations; ++i) t.Step();
    // Distance of each centre to its true plane (floor y = 1, back z = 4, side x = -1.5).
    const auto& s = t.state();
    double sum = 0;
    for (std::int64_t i = 0; i < s.size(); ++i) {
      const float* x = s.field.means.data() + i * 3;
      const sdk::label_t l = t.classes()[s.targets[i]];
      sum += l == 1 ? std::abs(x[1] - 1.f) : l == 2 ? std::abs(x[2] - 4.f) : std::abs(x[0] + 1.5f);
    }
    return sum / s.size();
  };
  const double with = spread(true), without = spread(false);
  EXPECT_LT(with, 0.8 * without) << "with " << with << " without " << without;
}

TEST(Trainer, ProgressCanStopEarlyAndSummaryHasFigures) {
  const auto scene = testing::MakeTestScene(32, 24, 2, 0.15f, 0.0f);
  OptimizerOptions o = SmallRun(100);
  int events = 0;
  sdk::GaussianField field;
  sdk::StageSummary summary;
  RunOptimization(o, InputOf(scene), [&](const sdk::ProgressEvent& e) { return ++events < 3; }, &field, &summary);
  EXPECT_TRUE(summary.stopped_early);
  EXPECT_EQ(events, 3);
  double iterations = -1, gaussians = -1, peak = -1;
  for (const auto& [name, value] : summary.figures) {
    if (name == "iterations") iterations = value;
    if (name == "gaussians") gaussians = value;
    if (name == "peak_memory_bytes") peak = value;
  }
  EXPECT_EQ(iterations, 30);
  EXPECT_EQ(gaussians, static_cast<double>(field.size()));
  EXPECT_GT(peak, 0);
}

TEST(Trainer, WithoutACloudStartsFromDepthLabelledByTheMasks) {
  const auto scene = testing::MakeTestScene(32, 24, 2, 0.15f, 0.0f);
  const sdk::SegmentedPointCloud cloud = CloudFromFrames(scene.frames, scene.masks, 500);
  ASSERT_GT(cloud.size(), 100u);
  EXPECT_LT(cloud.size(), 1000u);
  // Every point lies on the plane of its label (floor y = 1, back z = 4, side x = -1.5).
  int on_plane = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float* x = cloud.xyz.data() + i * 3;
    const double d = cloud.labels[i] == 1 ? std::abs(x[1] - 1.f) : cloud.labels[i] == 2 ? std::abs(x[2] - 4.f)
                                                                                          : std::abs(x[0] + 1.5f);
    on_plane += d < 0.15 ? 1 : 0;  // blended depth of large, grazing Gaussians is a little off
  }
  EXPECT_GT(on_plane, 0.8 * cloud.size());  // pixels at plane junctions mix two depths
  sdk::SegmentedPointCloud empty;
  sdk::OptimizationInput input = InputOf(scene);
  input.cloud = &empty;
  Trainer trainer(SmallRun(5), input);
  EXPECT_GT(trainer.gaussian_count(), 100);
  for (int i = 0; i < 5; ++i) trainer.Step();
  EXPECT_GT(trainer.losses().l1, 0);
}

TEST(Trainer, RejectsMismatchedMasksAndAnUnusableDevice) {
  const auto scene = testing::MakeTestScene(32, 24, 2, 0.15f, 0.0f);
  sdk::OptimizationInput input = InputOf(scene);
  input.masks = std::span<const sdk::MaskSet>(scene.masks.data(), 1);
  EXPECT_THROW(Trainer(SmallRun(1), input), ccgs::InputError);
  OptimizerOptions bad = SmallRun(1);
  bad.device = "cuda:" + std::to_string(core::CudaDeviceCount());  // one past the last GPU (or none)
  EXPECT_THROW(Trainer(bad, InputOf(scene)), ccgs::InputError);
  bad.device = "gpu";
  EXPECT_THROW(Trainer(bad, InputOf(scene)), ccgs::InputError);
}

TEST(Trainer, IdentityOnlyFromAFieldKeepsGeometryAndColourAndTrainsTheIdentities) {
  const auto scene = testing::MakeTestScene(48, 36, 6, 0.1f, 0.01f);
  // A start field: a short full run, its identities then scrambled so that L_2d has work to do.
  Trainer full(SmallRun(40), InputOf(scene));
  for (int i = 0; i < 40; ++i) full.Step();
  sdk::GaussianField start = full.Field();
  for (std::size_t j = 0; j < start.identity.size(); ++j) start.identity[j] *= (j % 3 == 0) ? -0.5f : 0.5f;
  OptimizerOptions o = SmallRun(60);
  o.train_geometry = false;
  o.densify_from = 0;  // schedules that would densify and refit planes in a full run
  o.densification_interval = 1;
  Trainer trainer(o, InputOf(scene), start);
  std::vector<std::string> names;
  double l2d_first = 0, l2d_late = 0;
  for (int i = 0; i < o.iterations; ++i) {
    trainer.Step();
    if (i < 6) l2d_first += trainer.losses().l2d / 6;
    if (i >= o.iterations - 6) l2d_late += trainer.losses().l2d / 6;
  }
  for (const TermLoss& t : trainer.losses().terms) names.push_back(t.name);
  EXPECT_EQ(names, (std::vector<std::string>{"l2d", "l3d"}));
  EXPECT_LT(l2d_late, 0.7 * l2d_first) << "first " << l2d_first;
  const sdk::GaussianField field = trainer.Field();
  test::ExpectSameGeometryAndColour(field, start);
  EXPECT_NE(field.identity, start.identity);
  EXPECT_EQ(trainer.densify_totals().cloned + trainer.densify_totals().split + trainer.densify_totals().pruned, 0);
  EXPECT_EQ(trainer.state().planes.valid_count(), 0);
  // Nothing to train is refused, naming the option.
  o.w_2d = o.w_3d = 0;
  try {
    Trainer refused(o, InputOf(scene), start);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'train_geometry'"), std::string::npos) << e.what();
  }
}

TEST(Schedule, ShortRunsNeitherResetNorPruneLargeAndLongRunsFollow3dgs) {
  auto resets = [](int iterations) {
    OptimizerOptions o;
    o.iterations = iterations;
    std::vector<int> at;
    for (int it = 0; it <= iterations; ++it) {
      if (o.OpacityResetAt(it)) at.push_back(it);
    }
    return at;
  };
  for (int iterations : {150, 700}) {
    OptimizerOptions o;
    o.iterations = iterations;
    EXPECT_TRUE(resets(iterations).empty()) << iterations;
    // Large Gaussians are pruned after the first reset interval, which lies past the window.
    EXPECT_GE(o.OpacityResetInterval(), o.DensifyUntil()) << iterations;
  }
  OptimizerOptions o;
  o.iterations = 700;
  EXPECT_EQ(o.DensifyFrom(), 12);
  EXPECT_EQ(o.DensifyUntil(), 350);
  EXPECT_EQ(resets(1100), std::vector<int>{500});
  EXPECT_EQ(resets(3000), (std::vector<int>{500, 1000}));
  EXPECT_EQ(resets(30000), (std::vector<int>{3000, 6000, 9000, 12000}));  // 3DGS's
  for (int iterations : {1100, 3000, 30000}) {
    for (int it : resets(iterations)) EXPECT_GE(iterations - it, OptimizerOptions::kOpacityRecovery);
  }
}

TEST(SpatialSubsample, KeepsSparseRegionsWhereEveryKthPointWouldNot) {
  // 9000 points packed in a 10 cm cube, then 1000 spread over a 10 m line: every 10th point would
  // keep 100 of the line; a voxel grid keeps the line nearly whole.
  std::vector<float> xyz;
  for (int i = 0; i < 9000; ++i) {
    xyz.insert(xyz.end(), {0.1f * (i % 21) / 21, 0.1f * ((i / 21) % 21) / 21, 0.1f * (i / 441) / 21});
  }
  for (int i = 0; i < 1000; ++i) xyz.insert(xyz.end(), {1.0f + 0.01f * i, 0, 0});
  const std::vector<std::size_t> kept = SpatialSubsample(xyz, 1000);
  EXPECT_LE(kept.size(), 1000u);
  EXPECT_GE(kept.size(), 900u);
  const auto on_line = std::count_if(kept.begin(), kept.end(), [](std::size_t i) { return i >= 9000; });
  EXPECT_GT(on_line, 600) << "of " << kept.size();
  EXPECT_TRUE(std::is_sorted(kept.begin(), kept.end()));
  EXPECT_EQ(SpatialSubsample(xyz, 20000).size(), 10000u);  // under the cap: every point
}

}  // namespace
}  // namespace ccgs::optim
