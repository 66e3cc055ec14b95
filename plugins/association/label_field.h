// The voxelised labelled field the pointmap associator accumulates: per voxel the running sums of
// position and colour and a few (label, votes) slots. It answers "which object owns this point"
// and becomes the segmented point cloud P^s (voxel centroids, majority label per voxel). Labels
// may be merged later (union-find), so every read resolves them through the current merges.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "ccgs/sdk/types.h"
#include "framework/algorithms/union_find.h"
#include "framework/algorithms/voxel_map.h"

namespace ccgs::association {

// Disjoint sets over labels (1..n): Find returns the surviving label of a merged group; labels
// never merged (or never seen, or <= 0) are their own.
class LabelUnion {
 public:
  sdk::label_t Find(sdk::label_t label) const;
  // Merges the groups of a and b; the smaller root survives. Returns the survivor.
  sdk::label_t Union(sdk::label_t a, sdk::label_t b);
  void Grow(sdk::label_t max_label);

 private:
  algorithms::UnionFind<sdk::label_t> sets_;
};

class LabelField {
 public:
  static constexpr int kSlots = 4;

  explicit LabelField(float voxel_size);

  float voxel_size() const { return voxel_size_; }
  std::size_t size() const { return voxels_.size(); }
  std::size_t memory_bytes() const;

  // Voxel index of a point, or VoxelMap::kMissing.
  std::int32_t Find(const float* xyz) const;
  // Majority label of a voxel after resolving merges (kNoObject when it has no votes).
  sdk::label_t MajorityLabel(std::int32_t voxel, const LabelUnion& merges) const;
  // Per resolved label (index), the voxels whose majority it is; sized max_label + 1.
  std::vector<std::int32_t> OwnedVoxels(const LabelUnion& merges, sdk::label_t max_label) const;
  // Calls fn(label, centroid) for every voxel with a majority label (resolved through `merges`).
  template <class Fn>
  void ForEachLabelledVoxel(const LabelUnion& merges, Fn&& fn) const {
    for (std::size_t i = 0; i < voxels_.size(); ++i) {
      const sdk::label_t label = MajorityLabel(static_cast<std::int32_t>(i), merges);
      if (label == sdk::kNoObject) continue;
      const Voxel& v = voxels_[i];
      const float inv = 1.0f / static_cast<float>(v.count);
      const float centroid[3] = {v.xyz_sum[0] * inv, v.xyz_sum[1] * inv, v.xyz_sum[2] * inv};
      fn(label, centroid);
    }
  }
  // Adds one observation of a point with colour and label (kNoObject adds geometry, no vote).
  void Add(const float* xyz, const std::uint8_t* rgb, sdk::label_t label);

  // P^s: one point per voxel that has a majority object label, labels resolved through `merges`
  // and then through `compact` (indexed by resolved label; 0 drops the point) when not empty.
  sdk::SegmentedPointCloud ToCloud(const LabelUnion& merges, const std::vector<sdk::label_t>& compact) const;

 private:
  struct Voxel {
    std::array<float, 3> xyz_sum{};
    std::array<std::uint32_t, 3> rgb_sum{};
    std::uint32_t count = 0;
    std::array<sdk::label_t, kSlots> labels{};
    std::array<std::uint16_t, kSlots> votes{};
  };
  float voxel_size_;
  float inv_voxel_;
  algorithms::VoxelMap map_;
  std::vector<Voxel> voxels_;
};

}  // namespace ccgs::association
