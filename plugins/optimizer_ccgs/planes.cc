#include "plugins/optimizer_ccgs/planes.h"

#include <algorithm>

#include "framework/algorithms/point_index.h"
#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "framework/render/plane_impl.h"
#include "plugins/optimizer_ccgs/training_ops.h"

namespace ccgs::optim {

LocalPlanes FitLocalPlanes(const float* means, std::int64_t count, const std::int32_t* classes, int k,
                           int skip_class) {
  CCGS_CHECK(k >= 3, "plane fit: k must be >= 3, got " << k);
  LocalPlanes planes;
  planes.points.assign(count * 3, 0.f);
  planes.normals.assign(count * 3, 0.f);
  planes.valid.assign(count, 0);
  int top = -1;
  for (std::int64_t i = 0; i < count; ++i) top = std::max(top, classes[i]);
  std::vector<std::vector<std::int64_t>> members(top + 1);
  for (std::int64_t i = 0; i < count; ++i) {
    if (classes[i] >= 0 && classes[i] != skip_class) members[classes[i]].push_back(i);
  }
  for (const auto& ids : members) {
    if (ids.size() < 3) continue;
    std::vector<float> xyz(ids.size() * 3);
    for (std::size_t j = 0; j < ids.size(); ++j) {
      for (int c = 0; c < 3; ++c) xyz[j * 3 + c] = means[ids[j] * 3 + c];
    }
    const algorithms::PointIndex index(xyz);
    const int kk = static_cast<int>(std::min<std::size_t>(k, ids.size()));
    core::ParallelForRange(static_cast<std::int64_t>(ids.size()), 512, [&](std::int64_t begin, std::int64_t end) {
      std::vector<std::uint32_t> near(kk);
      std::vector<std::int32_t> near32(kk);
      std::vector<float> d2(kk);
      for (std::int64_t j = begin; j < end; ++j) {
        const int found = index.Nearest(xyz.data() + j * 3, kk, near.data(), d2.data());
        for (int q = 0; q < found; ++q) near32[q] = static_cast<std::int32_t>(near[q]);
        render::Plane<float> plane;
        if (!render::FitPlane(xyz.data(), near32.data(), found, &plane)) continue;
        const std::int64_t g = ids[j];
        render::Store3(planes.points.data() + g * 3, plane.point);
        render::Store3(planes.normals.data() + g * 3, plane.normal);
        planes.valid[g] = 1;
      }
    });
  }
  return planes;
}

std::int64_t LocalPlanes::valid_count() const {
  return std::count(valid.begin(), valid.end(), std::uint8_t{1});
}

double PlaneLoss(const float* means, std::int64_t count, const LocalPlanes& planes, double weight, float* v_means) {
  CCGS_CHECK(static_cast<std::int64_t>(planes.size()) == count,
             "plane loss: " << planes.size() << " planes for " << count << " Gaussians");
  const std::int64_t valid = planes.valid_count();
  if (valid == 0) return 0.0;
  double sum = 0;
  PlaneLoss(core::Device{}, means, count, planes.points.data(), planes.normals.data(), planes.valid.data(),
            static_cast<float>(weight / static_cast<double>(valid)), v_means, &sum);
  return sum / static_cast<double>(valid);
}

}  // namespace ccgs::optim
