#include "framework/algorithms/point_index.h"

#include <algorithm>
#include <cmath>
#include <nanoflann.hpp>

#include "framework/core/check.h"
#include "framework/core/parallel_for.h"

namespace ccgs::algorithms {

namespace {

struct Cloud {
  std::vector<float> xyz;
  std::size_t kdtree_get_point_count() const { return xyz.size() / 3; }
  float kdtree_get_pt(std::size_t i, std::size_t dim) const { return xyz[i * 3 + dim]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Cloud>, Cloud, 3,
                                                 std::uint32_t>;

}  // namespace

struct PointIndex::Impl {
  Cloud cloud;
  std::unique_ptr<Tree> tree;
};

PointIndex::PointIndex(std::span<const float> xyz) : impl_(std::make_unique<Impl>()) {
  CCGS_CHECK(xyz.size() % 3 == 0, "PointIndex: xyz has " << xyz.size() << " floats, not a multiple of 3");
  impl_->cloud.xyz.assign(xyz.begin(), xyz.end());
  impl_->tree = std::make_unique<Tree>(3, impl_->cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
}

PointIndex::~PointIndex() = default;
PointIndex::PointIndex(PointIndex&&) noexcept = default;
PointIndex& PointIndex::operator=(PointIndex&&) noexcept = default;

std::size_t PointIndex::size() const { return impl_->cloud.kdtree_get_point_count(); }

int PointIndex::Nearest(const float* query, int k, std::uint32_t* indices, float* squared_distances) const {
  if (size() == 0 || k <= 0) return 0;
  return static_cast<int>(impl_->tree->knnSearch(query, static_cast<std::size_t>(k), indices, squared_distances));
}

std::int64_t PointIndex::Nearest(const float* query, float* squared_distance) const {
  std::uint32_t index = 0;
  float d2 = 0;
  if (Nearest(query, 1, &index, &d2) == 0) {
    if (squared_distance) *squared_distance = INFINITY;
    return -1;
  }
  if (squared_distance) *squared_distance = d2;
  return index;
}

std::vector<float> NearestDistances(const PointIndex& index, std::span<const float> query_xyz) {
  const std::int64_t n = static_cast<std::int64_t>(query_xyz.size() / 3);
  std::vector<float> out(n, INFINITY);
  core::ParallelFor(
      n,
      [&](std::int64_t i) {
        float d2 = INFINITY;
        if (index.Nearest(query_xyz.data() + i * 3, &d2) >= 0) out[i] = std::sqrt(d2);
      },
      256);
  return out;
}

double MedianSpacing(const PointIndex& index, std::span<const float> xyz) {
  const std::size_t n = xyz.size() / 3;
  CCGS_CHECK(index.size() == n, "MedianSpacing: the index holds " << index.size() << " points, not " << n);
  if (n < 2) return 0;
  const std::size_t stride = std::max<std::size_t>(1, n / 20000);
  std::vector<float> nearest((n + stride - 1) / stride);
  core::ParallelFor(
      static_cast<std::int64_t>(nearest.size()),
      [&](std::int64_t s) {
        std::uint32_t indices[2];
        float d2[2];
        index.Nearest(xyz.data() + static_cast<std::size_t>(s) * stride * 3, 2, indices, d2);
        nearest[static_cast<std::size_t>(s)] = std::sqrt(d2[1]);  // [0] is the point itself (or a twin)
      },
      256);
  const auto middle = nearest.begin() + static_cast<std::ptrdiff_t>(nearest.size() / 2);
  std::nth_element(nearest.begin(), middle, nearest.end());
  return *middle;
}

double MedianSpacing(std::span<const float> xyz) {
  if (xyz.size() < 6) return 0;
  return MedianSpacing(PointIndex(xyz), xyz);
}

}  // namespace ccgs::algorithms
