// Voxel keys and an open-addressing hash map from voxel key to a slot index: the spatial index of
// the pointmap associator's labelled field (one lookup per point, no pointer chasing).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

namespace ccgs::algorithms {

inline constexpr std::uint64_t kNoVoxel = ~std::uint64_t{0};

// Packs the voxel coordinates of a point (21 bits per axis, about ±10^6 voxels) into one key.
inline std::uint64_t VoxelKey(const float* p, float inv_voxel) {
  constexpr std::int64_t kBias = 1 << 20;
  const auto ix = static_cast<std::int64_t>(std::floor(p[0] * inv_voxel)) + kBias;
  const auto iy = static_cast<std::int64_t>(std::floor(p[1] * inv_voxel)) + kBias;
  const auto iz = static_cast<std::int64_t>(std::floor(p[2] * inv_voxel)) + kBias;
  constexpr std::int64_t kMax = (std::int64_t{1} << 21) - 1;
  if (ix < 0 || iy < 0 || iz < 0 || ix > kMax || iy > kMax || iz > kMax) return kNoVoxel;
  return (static_cast<std::uint64_t>(ix) << 42) | (static_cast<std::uint64_t>(iy) << 21) |
         static_cast<std::uint64_t>(iz);
}

// Key -> dense index (insertion order). Linear probing, grows at 50% load.
class VoxelMap {
 public:
  static constexpr std::int32_t kMissing = -1;

  VoxelMap() { Rehash(1 << 12); }

  std::int32_t Find(std::uint64_t key) const {
    std::size_t i = Hash(key) & mask_;
    while (true) {
      const std::uint64_t k = keys_[i];
      if (k == key) return values_[i];
      if (k == kNoVoxel) return kMissing;
      i = (i + 1) & mask_;
    }
  }

  // Index of `key`, inserting it with index size() when absent; *inserted says which.
  std::int32_t FindOrInsert(std::uint64_t key, bool* inserted) {
    if ((size_ + 1) * 2 > keys_.size()) Rehash(keys_.size() * 2);
    std::size_t i = Hash(key) & mask_;
    while (true) {
      const std::uint64_t k = keys_[i];
      if (k == key) {
        *inserted = false;
        return values_[i];
      }
      if (k == kNoVoxel) {
        keys_[i] = key;
        values_[i] = static_cast<std::int32_t>(size_);
        ++size_;
        *inserted = true;
        return values_[i];
      }
      i = (i + 1) & mask_;
    }
  }

  std::size_t size() const { return size_; }
  std::size_t memory_bytes() const { return keys_.capacity() * (sizeof(std::uint64_t) + sizeof(std::int32_t)); }
  void Clear() {
    std::fill(keys_.begin(), keys_.end(), kNoVoxel);
    size_ = 0;
  }

 private:
  static std::size_t Hash(std::uint64_t key) {
    key ^= key >> 31;
    key *= 0x7fb5d329728ea185ull;
    key ^= key >> 27;
    key *= 0x81dadef4bc2dd44dull;
    key ^= key >> 33;
    return static_cast<std::size_t>(key);
  }
  void Rehash(std::size_t capacity) {
    std::vector<std::uint64_t> old_keys = std::move(keys_);
    std::vector<std::int32_t> old_values = std::move(values_);
    keys_.assign(capacity, kNoVoxel);
    values_.assign(capacity, kMissing);
    mask_ = capacity - 1;
    for (std::size_t j = 0; j < old_keys.size(); ++j) {
      if (old_keys[j] == kNoVoxel) continue;
      std::size_t i = Hash(old_keys[j]) & mask_;
      while (keys_[i] != kNoVoxel) i = (i + 1) & mask_;
      keys_[i] = old_keys[j];
      values_[i] = old_values[j];
    }
  }

  std::vector<std::uint64_t> keys_;
  std::vector<std::int32_t> values_;
  std::size_t mask_ = 0;
  std::size_t size_ = 0;
};

}  // namespace ccgs::algorithms
