#include "framework/scene/scene_graph.h"

#include <gtest/gtest.h>

#include <cmath>

#include "framework/core/check.h"
#include "framework/scene/field_from_point_cloud.h"
#include "framework/scene/sh_rotation.h"

namespace ccgs::scene {
namespace {

sdk::GaussianField TestField(std::size_t n = 2000) {
  RandomFieldOptions o;
  o.gaussians = n;
  o.objects = 4;
  o.unlabelled_every = 7;
  return RandomField(o);
}

TEST(SceneGraph, OneNodePerObjectOwningExactlyItsGaussians) {
  const sdk::GaussianField field = TestField();
  const SceneGraph graph(field, {{2, "chair"}});
  ASSERT_EQ(graph.objects().size(), 4u);
  std::size_t total = graph.unlabelled().count();
  for (std::size_t o = 0; o < graph.objects().size(); ++o) {
    const ObjectNode& node = graph.objects()[o];
    EXPECT_EQ(node.id, static_cast<sdk::label_t>(o + 1));
    total += node.count();
    for (const std::uint32_t i : node.gaussians) {
      ASSERT_EQ(field.labels[i], node.id);
      for (int a = 0; a < 3; ++a) {
        EXPECT_GE(field.means[i * 3 + a], node.bounds.min[a]);
        EXPECT_LE(field.means[i * 3 + a], node.bounds.max[a]);
      }
    }
  }
  EXPECT_EQ(total, field.size());
  std::size_t unlabelled = 0;
  for (const auto l : field.labels) unlabelled += l == sdk::kNoObject;
  EXPECT_EQ(graph.unlabelled().count(), unlabelled);
  EXPECT_EQ(graph.Object(2).class_name, "chair");
  EXPECT_EQ(graph.Object(2).name, "chair_2");
  EXPECT_EQ(graph.Object(3).name, "object_3");
  EXPECT_NE(graph.Object(1).color, graph.Object(2).color);
}

TEST(SceneGraph, UnknownIdIsAnInputErrorListingTheIds) {
  SceneGraph graph(TestField());
  try {
    graph.RemoveObject(42);
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("object id 42 is not in the scene"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1, 2, 3, 4"), std::string::npos) << e.what();
  }
  EXPECT_THROW(graph.Object(sdk::kNoObject), InputError);
}

TEST(SceneGraph, InconsistentFieldIsRejected) {
  sdk::GaussianField field = TestField(100);
  field.log_scales.pop_back();
  EXPECT_THROW(SceneGraph{field}, InputError);
}

TEST(SceneGraph, RemoveObjectDropsItsGaussiansOnly) {
  const sdk::GaussianField field = TestField();
  SceneGraph graph(field);
  const std::size_t removed = graph.Object(3).count();
  graph.RemoveObject(3);
  EXPECT_EQ(graph.field().size(), field.size() - removed);
  EXPECT_EQ(graph.Find(3), nullptr);
  EXPECT_EQ(graph.objects().size(), 3u);
  // The remaining Gaussians are the original ones in the original order.
  std::size_t j = 0;
  for (std::size_t i = 0; i < field.size(); ++i) {
    if (field.labels[i] == 3) continue;
    ASSERT_EQ(graph.field().means[j * 3 + 1], field.means[i * 3 + 1]);
    ASSERT_EQ(graph.field().sh[j * 48 + 20], field.sh[i * 48 + 20]);
    ++j;
  }
}

TEST(SceneGraph, TranslateMovesOnlyThatObject) {
  const sdk::GaussianField field = TestField();
  SceneGraph graph(field);
  const Bounds before = graph.Object(2).bounds;
  graph.TranslateObject(2, {1.0f, -2.0f, 0.5f});
  for (std::size_t i = 0; i < field.size(); ++i) {
    const float dy = field.labels[i] == 2 ? -2.0f : 0.0f;
    ASSERT_FLOAT_EQ(graph.field().means[i * 3 + 1], field.means[i * 3 + 1] + dy);
  }
  EXPECT_FLOAT_EQ(graph.Object(2).bounds.min[0], before.min[0] + 1.0f);
  EXPECT_FLOAT_EQ(graph.Object(2).bounds.max[2], before.max[2] + 0.5f);
}

TEST(SceneGraph, RotateTurnsCentresOrientationsAndColourTogether) {
  const sdk::GaussianField field = TestField();
  SceneGraph graph(field);
  const std::array<float, 3> pivot = {1, 2, 3};
  const double half = M_PI / 4;  // 90 degrees about z
  graph.RotateObject(1, {std::cos(half), 0, 0, std::sin(half)}, pivot);
  const auto& g = graph.field();
  for (std::size_t i = 0; i < field.size(); ++i) {
    const float* before = &field.means[i * 3];
    const float* after = &g.means[i * 3];
    if (field.labels[i] != 1) {
      ASSERT_EQ(after[0], before[0]);
      continue;
    }
    // (x, y) -> (-y, x) about the pivot
    EXPECT_NEAR(after[0], pivot[0] - (before[1] - pivot[1]), 1e-5);
    EXPECT_NEAR(after[1], pivot[1] + (before[0] - pivot[0]), 1e-5);
    EXPECT_NEAR(after[2], before[2], 1e-5);
    // Each Gaussian's principal axes turn too: R_new = Rz * R_old.
    const auto r_old = QuaternionToMatrix({field.rotations[i * 4], field.rotations[i * 4 + 1],
                                           field.rotations[i * 4 + 2], field.rotations[i * 4 + 3]});
    const auto r_new = QuaternionToMatrix({g.rotations[i * 4], g.rotations[i * 4 + 1], g.rotations[i * 4 + 2],
                                           g.rotations[i * 4 + 3]});
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(r_new[0 * 3 + c], -r_old[1 * 3 + c], 1e-5);
      EXPECT_NEAR(r_new[1 * 3 + c], r_old[0 * 3 + c], 1e-5);
    }
    // Colour seen from the turned direction equals colour seen from the old one: d = +x -> +y.
    const auto bx = ShBasis123(1, 0, 0), by = ShBasis123(0, 1, 0);
    for (int ch = 0; ch < 3; ++ch) {
      double c_old = 0, c_new = 0;
      for (int k = 1; k < 16; ++k) {
        c_old += bx[k - 1] * field.sh[i * 48 + k * 3 + ch];
        c_new += by[k - 1] * g.sh[i * 48 + k * 3 + ch];
      }
      EXPECT_NEAR(c_new, c_old, 1e-4);
    }
  }
}

TEST(SceneGraph, ExtractGivesAFieldOfTheObjectAlone) {
  const sdk::GaussianField field = TestField();
  const SceneGraph graph(field);
  const sdk::GaussianField part = graph.ExtractObject(4);
  ASSERT_EQ(part.size(), graph.Object(4).count());
  for (std::size_t j = 0; j < part.size(); ++j) {
    const std::uint32_t i = graph.Object(4).gaussians[j];
    ASSERT_EQ(part.labels[j], 4);
    ASSERT_EQ(part.opacity_logits[j], field.opacity_logits[i]);
    ASSERT_EQ(part.identity[j * 16 + 5], field.identity[i * 16 + 5]);
  }
  EXPECT_EQ(part.class_labels, field.class_labels);
  EXPECT_EQ(graph.field().size(), field.size());
}

TEST(FieldFromPointCloud, OneGaussianPerPointWithItsColourAndLabel) {
  sdk::SegmentedPointCloud cloud;
  cloud.xyz = {0, 0, 1, 1, 2, 3};
  cloud.rgb = {255, 0, 128, 0, 255, 0};
  cloud.labels = {5, 0};
  const auto f = FieldFromPointCloud(cloud, 0.02f);
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f.labels, cloud.labels);
  EXPECT_NEAR(std::exp(f.log_scales[4]), 0.02f, 1e-7);
  EXPECT_NEAR(0.5f + 0.28209479f * f.sh[0], 1.0f, 1e-6);
  EXPECT_NEAR(0.5f + 0.28209479f * f.sh[2], 128 / 255.0f, 1e-6);
  // The classifier maps each label's identity back to the label.
  ASSERT_EQ(f.class_labels.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    int best = 0;
    float best_logit = -1e9f;
    for (std::size_t k = 0; k < 2; ++k) {
      float logit = f.classifier_bias[k];
      for (int d = 0; d < 16; ++d) logit += f.classifier_weights[k * 16 + d] * f.identity[i * 16 + d];
      if (logit > best_logit) best_logit = logit, best = static_cast<int>(k);
    }
    EXPECT_EQ(f.class_labels[best], f.labels[i]);
  }
  FieldFromPointCloudOptions bad;
  bad.opacity = 1.0f;
  EXPECT_THROW(FieldFromPointCloud(cloud, bad), InputError);
}

}  // namespace
}  // namespace ccgs::scene
