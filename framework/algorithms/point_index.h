// A k-d tree over 3D points (flat xyz floats) for nearest-neighbour queries: neighbour searches in
// the optimiser and the pointmap associator, label transfer and Chamfer distance in the field
// metrics. nanoflann stays behind this header.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace ccgs::algorithms {

class PointIndex {
 public:
  // Indexes `xyz` ([N * 3]); the points are copied, so `xyz` may go away afterwards.
  explicit PointIndex(std::span<const float> xyz);
  ~PointIndex();
  PointIndex(PointIndex&&) noexcept;
  PointIndex& operator=(PointIndex&&) noexcept;

  std::size_t size() const;
  // Up to k nearest points of `query` (3 floats), closest first: indices into the indexed points
  // and squared distances. Returns how many were found (min(k, size())).
  int Nearest(const float* query, int k, std::uint32_t* indices, float* squared_distances) const;
  // The nearest point's index and squared distance; index -1 when the index is empty.
  std::int64_t Nearest(const float* query, float* squared_distance) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Distance from every query point to its nearest indexed point ([M]); threaded.
std::vector<float> NearestDistances(const PointIndex& index, std::span<const float> query_xyz);

// The spacing of a point set (a field's Gaussian centres, a segmented point cloud): the median
// distance from a point to its nearest other point, over at most 20000 evenly strided points
// (deterministic). 0 for fewer than two points. `index` must index exactly `xyz`; the overload
// without it builds one.
double MedianSpacing(const PointIndex& index, std::span<const float> xyz);
double MedianSpacing(std::span<const float> xyz);

}  // namespace ccgs::algorithms
