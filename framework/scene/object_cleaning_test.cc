#include "framework/scene/object_cleaning.h"

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <filesystem>
#include <random>
#include <unistd.h>

#include "framework/core/check.h"
#include "framework/scene/field_from_point_cloud.h"
#include "framework/scene/field_ply.h"
#include "framework/scene/scene_graph.h"

namespace ccgs::scene {
namespace {

// A table top (object 1: 40 x 40 Gaussians on a 1 cm grid at z = 0.75) with strays: 12 specks
// of it on a wall far away (x = 3, where nothing else is), 6 inside a poster (object 2, a 30 x 30
// grid on that wall near y = 1), and a leg (a short column under the table, joined to it).
sdk::SegmentedPointCloud Room() {
  sdk::SegmentedPointCloud cloud;
  auto add = [&](float x, float y, float z, sdk::label_t label) {
    cloud.xyz.insert(cloud.xyz.end(), {x, y, z});
    cloud.rgb.insert(cloud.rgb.end(), {100, 100, 100});
    cloud.labels.push_back(label);
  };
  for (int i = 0; i < 40; ++i) {
    for (int j = 0; j < 40; ++j) add(0.01f * i, 0.01f * j, 0.75f, 1);
  }
  for (int k = 1; k <= 20; ++k) add(0.2f, 0.2f, 0.75f - 0.01f * k, 1);  // the leg
  for (int i = 0; i < 30; ++i) {
    for (int j = 0; j < 30; ++j) add(3.0f, 1.0f + 0.01f * i, 1.0f + 0.01f * j, 2);
  }
  for (int k = 0; k < 4; ++k) {
    for (int m = 0; m < 3; ++m) add(3.0f, -1.0f + 0.01f * k, 1.5f + 0.01f * m, 1);  // 12 specks alone
  }
  for (int k = 0; k < 3; ++k) {
    for (int m = 0; m < 2; ++m) add(3.001f, 1.1f + 0.01f * k, 1.1f + 0.01f * m, 1);  // 6 in the poster
  }
  return cloud;
}

TEST(ObjectCleaning, SpacingAndClusters) {
  const sdk::GaussianField field = FieldFromPointCloud(Room(), 0.005f);
  std::vector<std::uint32_t> table;
  for (std::uint32_t i = 0; i < field.size(); ++i) {
    if (field.labels[i] == 1) table.push_back(i);
  }
  const auto clusters = SpatialClusters(field.means, table, 0.03);
  ASSERT_EQ(clusters.size(), 3u);
  EXPECT_EQ(clusters[0].size(), 1620u);  // top and leg
  EXPECT_EQ(clusters[1].size(), 12u);
  EXPECT_EQ(clusters[2].size(), 6u);
  EXPECT_THROW(SpatialClusters(field.means, table, 0), Error);
}

TEST(ObjectCleaning, StraysGoToTheSurroundingObjectOrUnlabelled) {
  sdk::GaussianField field = FieldFromPointCloud(Room(), 0.005f);
  const std::vector<sdk::label_t> before = field.labels;
  const CleanSummary summary = CleanObjectLabels(field);
  EXPECT_NEAR(summary.radius, 0.04, 1e-3);
  EXPECT_NEAR(summary.min_distance, 0.1, 1e-3);
  EXPECT_EQ(summary.moved, 18u);
  ASSERT_EQ(summary.objects.size(), 2u);
  const ObjectCleaning& table = summary.objects[0];
  EXPECT_EQ(table.id, 1);
  EXPECT_EQ(table.gaussians, 1638u);
  // The neighbourhood vote gave the 6 specks in the poster to the poster (their neighbours there
  // are the poster's); the 12 alone are a stray cluster of the table far from its body, with no
  // other object around them, and tiny: unlabelled. The poster's Gaussians 2 m away do not vote.
  EXPECT_EQ(table.clusters, 2u);
  EXPECT_EQ(table.main_body, 1620u);
  EXPECT_EQ(table.moved, 18u);
  EXPECT_EQ(table.voted_away, 6u);
  EXPECT_EQ(summary.voted, 6u);
  EXPECT_EQ(table.moved_to.at(sdk::kNoObject), 12u);
  EXPECT_EQ(table.moved_to.at(2), 6u);
  EXPECT_EQ(summary.objects[1].moved, 0u);
  // Only the strays changed label.
  std::size_t changed = 0;
  for (std::size_t i = 0; i < field.size(); ++i) changed += field.labels[i] != before[i];
  EXPECT_EQ(changed, 18u);
  // The table's box is the table's again: 0.39 x 0.39 x 0.2 instead of reaching the wall.
  const SceneGraph graph(std::move(field));
  const Bounds& box = graph.Object(1).bounds;
  EXPECT_NEAR(box.max[0] - box.min[0], 0.39, 1e-5);
  EXPECT_NEAR(box.max[2] - box.min[2], 0.20, 1e-5);
  EXPECT_NE(summary.Brief().find("object 1: 18 of 1638 (to unlabelled 12, to 2 6)"), std::string::npos) << summary.Brief();
}

TEST(ObjectCleaning, LargeNearOrUnsurroundedClustersStay) {
  // Without the neighbourhood vote, only the stray rule moves Gaussians.
  sdk::GaussianField field = FieldFromPointCloud(Room(), 0.005f);
  CleanOptions options;
  options.neighbours = 0;
  options.max_fraction = 0.005;  // 12 specks are more than 0.5% of 1620: they stay; 6 are less
  CleanSummary summary = CleanObjectLabels(field, options);
  EXPECT_EQ(summary.moved, 6u);
  EXPECT_EQ(summary.voted, 0u);
  EXPECT_EQ(summary.objects[0].moved_to.at(2), 6u);  // the poster surrounds them
  field = FieldFromPointCloud(Room(), 0.005f);
  options = {};
  options.neighbours = 0;
  options.min_distance = 5.0;  // nothing is that far from the table
  summary = CleanObjectLabels(field, options);
  EXPECT_EQ(summary.moved, 0u);
  // A stray that nothing surrounds and that is more than tiny_fraction of the body stays (a wall's
  // separate piece); the 6 in the poster still go.
  field = FieldFromPointCloud(Room(), 0.005f);
  options = {};
  options.neighbours = 0;
  options.tiny_fraction = 0.005;
  summary = CleanObjectLabels(field, options);
  EXPECT_EQ(summary.moved, 6u);
  options = {};
  options.max_fraction = 1.5;
  EXPECT_THROW(options.Check(), InputError);
  options = {};
  options.neighbours = -1;
  EXPECT_THROW(options.Check(), InputError);
}

// The neighbourhood vote: specks of an object's label inside another object (a mask that spilled
// over a few pixels of the floor in one view) go back to the object they lie in, while the
// object's own Gaussians, its edge included, keep their label.
TEST(ObjectCleaning, TheNeighbourhoodVoteGivesSpecksBackToTheSurfaceTheyLieIn) {
  sdk::SegmentedPointCloud cloud;
  const auto speck = [](int i, int j) { return i >= 45 && i < 48 && j >= 20 && j < 23; };
  for (int i = 0; i < 60; ++i) {
    for (int j = 0; j < 60; ++j) {
      // A floor (1) on a 1 cm grid with a rug (2) on x < 0.3, and a 3 x 3 speck of the rug's label
      // on the floor 15 cm from the rug.
      const sdk::label_t label = i < 30 || speck(i, j) ? 2 : 1;
      cloud.xyz.insert(cloud.xyz.end(), {0.01f * i, 0.01f * j, 0.0f});
      cloud.rgb.insert(cloud.rgb.end(), {90, 90, 90});
      cloud.labels.push_back(label);
    }
  }
  sdk::GaussianField field = FieldFromPointCloud(cloud, 0.005f);
  CleanOptions options;
  options.max_fraction = 1e-6;  // no strays: the vote alone
  const CleanSummary summary = CleanObjectLabels(field, options);
  std::size_t rug = 0, speck_floor = 0;
  for (std::size_t k = 0; k < field.size(); ++k) {
    const int i = static_cast<int>(std::lround(field.means[k * 3] / 0.01f));
    const int j = static_cast<int>(std::lround(field.means[k * 3 + 1] / 0.01f));
    rug += i < 30 && field.labels[k] == 2;
    speck_floor += speck(i, j) && field.labels[k] == 1;
  }
  EXPECT_EQ(rug, 30u * 60u);  // the rug keeps every Gaussian of its own, its edge column too
  EXPECT_EQ(speck_floor, 9u);
  EXPECT_EQ(summary.voted, 9u);
  EXPECT_EQ(summary.moved, 9u);
  const ObjectCleaning& rug_report = summary.objects[1];
  EXPECT_EQ(rug_report.id, 2);
  EXPECT_EQ(rug_report.voted_away, 9u);
  EXPECT_EQ(rug_report.moved_to.at(1), 9u);
}

}  // namespace
}  // namespace ccgs::scene
