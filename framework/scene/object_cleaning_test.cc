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
  EXPECT_NEAR(FieldSpacing(field.means), 0.01, 1e-4);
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
  EXPECT_NEAR(summary.radius, 0.03, 1e-3);
  EXPECT_NEAR(summary.min_distance, 0.1, 1e-3);
  EXPECT_EQ(summary.moved, 18u);
  ASSERT_EQ(summary.objects.size(), 2u);
  const ObjectCleaning& table = summary.objects[0];
  EXPECT_EQ(table.id, 1);
  EXPECT_EQ(table.gaussians, 1638u);
  EXPECT_EQ(table.clusters, 3u);
  EXPECT_EQ(table.main_body, 1620u);
  EXPECT_EQ(table.moved, 18u);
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

TEST(ObjectCleaning, LargeOrNearClustersStay) {
  sdk::GaussianField field = FieldFromPointCloud(Room(), 0.005f);
  CleanOptions options;
  options.max_fraction = 0.005;  // 12 specks are more than 0.5% of 1620: they stay; 6 are less
  CleanSummary summary = CleanObjectLabels(field, options);
  EXPECT_EQ(summary.moved, 6u);
  field = FieldFromPointCloud(Room(), 0.005f);
  options = {};
  options.min_distance = 5.0;  // nothing is that far from the table
  summary = CleanObjectLabels(field, options);
  EXPECT_EQ(summary.moved, 0u);
  options = {};
  options.max_fraction = 1.5;
  EXPECT_THROW(options.Check(), InputError);
}

TEST(SceneGraphObjectEdits, RenameMergeSplitKeepTheGraphAndTheSidecarConsistent) {
  SceneGraph graph(FieldFromPointCloud(Room(), 0.005f), {{2, "poster"}});
  EXPECT_EQ(graph.Object(1).name, "object_1");
  EXPECT_EQ(graph.Object(2).name, "poster_2");
  graph.RenameObject(1, "oak table");
  EXPECT_EQ(graph.Object(1).name, "oak table");
  EXPECT_THROW(graph.RenameObject(1, ""), InputError);
  EXPECT_THROW(graph.RenameObject(1, "a\nb"), InputError);
  EXPECT_THROW(graph.RenameObject(9, "x"), InputError);

  // Split: the table's three clusters; the 6-Gaussian one is below 20 and stays.
  const auto created = graph.SplitObject(1, 0.03, 10);
  ASSERT_EQ(created, (std::vector<sdk::label_t>{3}));
  EXPECT_EQ(graph.Object(1).count(), 1626u);
  EXPECT_EQ(graph.Object(3).count(), 12u);
  EXPECT_EQ(graph.Object(1).name, "oak table");  // the largest part keeps the id and the name
  EXPECT_EQ(graph.Object(3).name, "object_3");

  // Merge the specks back; the classifier's class of 3 (none here) and the names follow.
  graph.RenameObject(3, "specks");
  EXPECT_EQ(graph.MergeObjects(1, 3), 12u);
  EXPECT_EQ(graph.Find(3), nullptr);
  EXPECT_EQ(graph.Object(1).count(), 1638u);
  EXPECT_FALSE(graph.object_names().contains(3));
  EXPECT_THROW(graph.MergeObjects(1, 1), InputError);
  EXPECT_THROW(graph.MergeObjects(1, 7), InputError);

  // A merge maps the classifier's class too, so rendered segmentation agrees with the labels.
  const std::vector<sdk::label_t> classes_before = graph.field().class_labels;
  ASSERT_NE(std::find(classes_before.begin(), classes_before.end(), 2), classes_before.end());
  graph.MergeObjects(1, 2);
  for (const sdk::label_t c : graph.field().class_labels) EXPECT_NE(c, 2);

  // Names and the up axis travel through the field's sidecar.
  graph.set_up({{0, 0, 1}, "option"});
  const FieldMetadata metadata = MetadataOf(graph);
  EXPECT_EQ(metadata.object_names.at(1), "oak table");
  const auto dir = std::filesystem::temp_directory_path() / ("ccgs_object_edits_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  WriteFieldPly(dir / "field.ply", graph.field(), {}, &metadata);
  FieldMetadata back;
  SceneGraph read(ReadFieldPly(dir / "field.ply", &back), back.class_names);
  ApplyMetadata(read, back);
  EXPECT_EQ(read.Object(1).name, "oak table");
  EXPECT_EQ(read.up().Name(), "+z");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ccgs::scene
