// The shared algorithms: k-d tree queries against brute force, the voxel hash map and union-find.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "framework/algorithms/point_index.h"
#include "framework/algorithms/union_find.h"
#include "framework/algorithms/voxel_map.h"
#include "framework/core/check.h"

namespace ccgs::algorithms {
namespace {

TEST(PointIndex, NearestNeighboursAreSortedAndExact) {
  std::vector<float> xyz = {0, 0, 0, 1, 0, 0, 3, 0, 0, 10, 0, 0};
  PointIndex index(xyz);
  const float q[3] = {2.9f, 0, 0};
  std::uint32_t ids[3];
  float d2[3];
  ASSERT_EQ(index.Nearest(q, 3, ids, d2), 3);
  EXPECT_EQ(ids[0], 2u);
  EXPECT_EQ(ids[1], 1u);
  EXPECT_EQ(ids[2], 0u);
  EXPECT_NEAR(d2[1], 1.9f * 1.9f, 1e-5);
}

TEST(PointIndex, MatchesBruteForceAndHandlesEmpty) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  std::vector<float> xyz(300 * 3), query(50 * 3);
  for (float& v : xyz) v = u(rng);
  for (float& v : query) v = u(rng);
  const PointIndex index(xyz);
  EXPECT_EQ(index.size(), 300u);
  const std::vector<float> distances = NearestDistances(index, query);
  ASSERT_EQ(distances.size(), 50u);
  for (int q = 0; q < 50; ++q) {
    float best = INFINITY;
    for (int i = 0; i < 300; ++i) {
      float d2 = 0;
      for (int a = 0; a < 3; ++a) d2 += (xyz[i * 3 + a] - query[q * 3 + a]) * (xyz[i * 3 + a] - query[q * 3 + a]);
      best = std::min(best, d2);
    }
    EXPECT_NEAR(distances[q], std::sqrt(best), 1e-6f);
  }
  const PointIndex empty(std::span<const float>{});
  float d2 = 0;
  EXPECT_EQ(empty.Nearest(query.data(), &d2), -1);
  EXPECT_TRUE(std::isinf(d2));
  EXPECT_THROW(PointIndex(std::vector<float>{1, 2}), std::exception);
}

// A 40 x 40 grid at 1 cm with a few far strays: the median nearest distance is the grid's step,
// whatever the strays; one point, or none, has no spacing; a point with a twin has spacing 0.
TEST(MedianSpacing, IsTheMedianNearestOtherPointDistance) {
  std::vector<float> xyz;
  for (int i = 0; i < 40; ++i) {
    for (int j = 0; j < 40; ++j) xyz.insert(xyz.end(), {0.01f * i, 0.02f + 0.01f * j, 1.f});
  }
  for (int s = 0; s < 30; ++s) xyz.insert(xyz.end(), {5.f + s, -3.f * s, 7.f});  // 30 strays, metres apart
  EXPECT_NEAR(MedianSpacing(xyz), 0.01, 1e-6);
  const PointIndex index(xyz);
  EXPECT_EQ(MedianSpacing(index, xyz), MedianSpacing(xyz));
  EXPECT_EQ(MedianSpacing(std::vector<float>{1, 2, 3}), 0.0);
  EXPECT_EQ(MedianSpacing(std::vector<float>{}), 0.0);
  EXPECT_NEAR(MedianSpacing(std::vector<float>{0, 0, 0, 3, 4, 0, 0, 0, 1}), 1.0, 1e-6);  // 1, 5, 1: median 1
  EXPECT_EQ(MedianSpacing(std::vector<float>{0, 0, 0, 0, 0, 0, 2, 0, 0}), 0.0);           // twins: 0, 0, 2
  // Strided beyond 20000 points: 250 x 100 at 2 mm.
  std::vector<float> large;
  for (int i = 0; i < 250; ++i) {
    for (int j = 0; j < 100; ++j) large.insert(large.end(), {0.002f * i, 0.002f * j, 0.f});
  }
  EXPECT_NEAR(MedianSpacing(large), 0.002, 1e-6);
  EXPECT_THROW(MedianSpacing(index, large), Error);
}

TEST(VoxelMap, KeysAndInsertionOrderSurviveRehash) {
  const float a[3] = {0.05f, 0.05f, 0.05f}, b[3] = {0.09f, 0.01f, 0.02f}, c[3] = {-0.05f, 0.05f, 0.05f};
  EXPECT_EQ(VoxelKey(a, 10.f), VoxelKey(b, 10.f));  // same 0.1 voxel
  EXPECT_NE(VoxelKey(a, 10.f), VoxelKey(c, 10.f));  // floor, not truncation, at 0
  const float far[3] = {1e7f, 0, 0};
  EXPECT_EQ(VoxelKey(far, 1.f), kNoVoxel);
  VoxelMap map;
  bool inserted = false;
  for (std::uint64_t k = 0; k < 20000; ++k) {
    EXPECT_EQ(map.FindOrInsert(k * 7919, &inserted), static_cast<std::int32_t>(k));
    EXPECT_TRUE(inserted);
  }
  EXPECT_EQ(map.size(), 20000u);
  EXPECT_EQ(map.FindOrInsert(5 * 7919, &inserted), 5);
  EXPECT_FALSE(inserted);
  EXPECT_EQ(map.Find(19999u * 7919), 19999);
  EXPECT_EQ(map.Find(3), VoxelMap::kMissing);
  map.Clear();
  EXPECT_EQ(map.size(), 0u);
  EXPECT_EQ(map.Find(5 * 7919), VoxelMap::kMissing);
}

TEST(UnionFind, LinkKeepsTheChosenRootAndCountsSizes) {
  UnionFind<int> sets(6);
  sets.Link(3, 1);  // 3 survives although it is larger
  EXPECT_EQ(sets.Find(1), 3);
  EXPECT_EQ(sets.SetSize(3), 2u);
  EXPECT_EQ(sets.UnionBySize(0, 1), 3);  // the larger set's root survives
  EXPECT_EQ(sets.Find(0), 3);
  EXPECT_EQ(sets.SetSize(3), 3u);
  EXPECT_EQ(sets.Find(5), 5);
  sets.Grow(8);
  EXPECT_EQ(sets.size(), 8u);
  EXPECT_EQ(sets.Find(7), 7);
  EXPECT_EQ(sets.SetSize(7), 1u);
  EXPECT_THROW(sets.Link(1, 5), std::exception);  // 1 is no longer a root
}

}  // namespace
}  // namespace ccgs::algorithms
