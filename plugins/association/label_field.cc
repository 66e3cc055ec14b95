#include "plugins/association/label_field.h"

#include <algorithm>
#include <cmath>

#include "framework/core/check.h"

namespace ccgs::association {

sdk::label_t LabelUnion::Find(sdk::label_t label) const {
  if (label <= 0 || static_cast<std::size_t>(label) >= sets_.size()) return label;
  return sets_.Find(label);
}

void LabelUnion::Grow(sdk::label_t max_label) {
  if (max_label >= 0) sets_.Grow(static_cast<std::size_t>(max_label) + 1);
}

sdk::label_t LabelUnion::Union(sdk::label_t a, sdk::label_t b) {
  Grow(std::max(a, b));
  a = Find(a);
  b = Find(b);
  if (a == b) return a;
  if (b < a) std::swap(a, b);
  sets_.Link(a, b);
  return a;
}

LabelField::LabelField(float voxel_size) : voxel_size_(voxel_size), inv_voxel_(1.0f / voxel_size) {
  CCGS_CHECK(std::isfinite(voxel_size) && voxel_size > 0, "LabelField: voxel size " << voxel_size << " must be > 0");
}

std::size_t LabelField::memory_bytes() const { return map_.memory_bytes() + voxels_.capacity() * sizeof(Voxel); }

std::int32_t LabelField::Find(const float* xyz) const {
  const std::uint64_t key = algorithms::VoxelKey(xyz, inv_voxel_);
  return key == algorithms::kNoVoxel ? algorithms::VoxelMap::kMissing : map_.Find(key);
}

sdk::label_t LabelField::MajorityLabel(std::int32_t voxel, const LabelUnion& merges) const {
  const Voxel& v = voxels_[voxel];
  std::array<sdk::label_t, kSlots> roots{};
  std::array<int, kSlots> totals{};
  int n = 0;
  for (int s = 0; s < kSlots; ++s) {
    if (v.votes[s] == 0) continue;
    const sdk::label_t root = merges.Find(v.labels[s]);
    int k = 0;
    while (k < n && roots[k] != root) ++k;
    if (k == n) {
      roots[n] = root;
      totals[n++] = 0;
    }
    totals[k] += v.votes[s];
  }
  sdk::label_t best = sdk::kNoObject;
  int best_votes = 0;
  for (int k = 0; k < n; ++k) {
    if (totals[k] > best_votes) {
      best_votes = totals[k];
      best = roots[k];
    }
  }
  return best;
}

std::vector<std::int32_t> LabelField::OwnedVoxels(const LabelUnion& merges, sdk::label_t max_label) const {
  std::vector<std::int32_t> owned(static_cast<std::size_t>(max_label) + 1, 0);
  for (std::size_t i = 0; i < voxels_.size(); ++i) {
    const sdk::label_t label = MajorityLabel(static_cast<std::int32_t>(i), merges);
    if (label > 0 && label <= max_label) ++owned[label];
  }
  return owned;
}

void LabelField::Add(const float* xyz, const std::uint8_t* rgb, sdk::label_t label) {
  const std::uint64_t key = algorithms::VoxelKey(xyz, inv_voxel_);
  if (key == algorithms::kNoVoxel) return;
  bool inserted = false;
  const std::int32_t index = map_.FindOrInsert(key, &inserted);
  if (inserted) voxels_.emplace_back();
  Voxel& v = voxels_[index];
  for (int c = 0; c < 3; ++c) {
    v.xyz_sum[c] += xyz[c];
    if (rgb) v.rgb_sum[c] += rgb[c];
  }
  ++v.count;
  if (label == sdk::kNoObject) return;
  // Misra-Gries style: a label takes a free slot, else every slot loses one vote.
  int free_slot = -1;
  for (int s = 0; s < kSlots; ++s) {
    if (v.votes[s] != 0 && v.labels[s] == label) {
      if (v.votes[s] < 0xffff) ++v.votes[s];
      return;
    }
    if (v.votes[s] == 0 && free_slot < 0) free_slot = s;
  }
  if (free_slot >= 0) {
    v.labels[free_slot] = label;
    v.votes[free_slot] = 1;
    return;
  }
  for (int s = 0; s < kSlots; ++s) --v.votes[s];
}

sdk::SegmentedPointCloud LabelField::ToCloud(const LabelUnion& merges,
                                             const std::vector<sdk::label_t>& compact) const {
  sdk::SegmentedPointCloud cloud;
  for (std::size_t i = 0; i < voxels_.size(); ++i) {
    sdk::label_t label = MajorityLabel(static_cast<std::int32_t>(i), merges);
    if (label == sdk::kNoObject) continue;
    if (!compact.empty()) {
      label = static_cast<std::size_t>(label) < compact.size() ? compact[label] : sdk::kNoObject;
      if (label == sdk::kNoObject) continue;
    }
    const Voxel& v = voxels_[i];
    const float inv = 1.0f / static_cast<float>(v.count);
    for (int c = 0; c < 3; ++c) {
      cloud.xyz.push_back(v.xyz_sum[c] * inv);
      cloud.rgb.push_back(static_cast<std::uint8_t>(std::lround(static_cast<double>(v.rgb_sum[c]) / v.count)));
    }
    cloud.labels.push_back(label);
  }
  return cloud;
}

}  // namespace ccgs::association
