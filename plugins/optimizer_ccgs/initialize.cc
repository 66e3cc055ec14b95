#include "plugins/optimizer_ccgs/initialize.h"

#include <algorithm>
#include <unordered_set>
#include <cmath>
#include <random>

#include "framework/algorithms/point_index.h"
#include "framework/core/check.h"
#include "framework/core/parallel_for.h"
#include "framework/render/sh_impl.h"

namespace ccgs::optim {

std::vector<sdk::label_t> CollectClasses(std::span<const sdk::MaskSet> masks, const sdk::SegmentedPointCloud& cloud) {
  std::vector<sdk::label_t> classes(cloud.labels.begin(), cloud.labels.end());
  for (const auto& m : masks) {
    std::vector<sdk::label_t> frame(m.labels.pixels.begin(), m.labels.pixels.end());
    std::sort(frame.begin(), frame.end());
    frame.erase(std::unique(frame.begin(), frame.end()), frame.end());
    classes.insert(classes.end(), frame.begin(), frame.end());
  }
  std::sort(classes.begin(), classes.end());
  classes.erase(std::unique(classes.begin(), classes.end()), classes.end());
  return classes;
}

int ClassIndex(const std::vector<sdk::label_t>& classes, sdk::label_t label) {
  auto it = std::lower_bound(classes.begin(), classes.end(), label);
  return (it != classes.end() && *it == label) ? static_cast<int>(it - classes.begin()) : -1;
}

std::vector<std::size_t> SpatialSubsample(std::span<const float> xyz, std::int64_t max_points) {
  const std::size_t total = xyz.size() / 3;
  const std::size_t limit = static_cast<std::size_t>(std::max<std::int64_t>(1, max_points));
  std::vector<std::size_t> all(total);
  for (std::size_t i = 0; i < total; ++i) all[i] = i;
  if (total <= limit) return all;
  float lo[3], hi[3];
  for (int c = 0; c < 3; ++c) lo[c] = hi[c] = xyz[c];
  for (std::size_t i = 0; i < total; ++i) {
    for (int c = 0; c < 3; ++c) {
      const float v = xyz[i * 3 + c];
      if (!std::isfinite(v)) continue;  // InitializeField reports it
      lo[c] = std::min(lo[c], v), hi[c] = std::max(hi[c], v);
    }
  }
  const double diagonal = std::sqrt(double(hi[0] - lo[0]) * (hi[0] - lo[0]) + double(hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                    double(hi[2] - lo[2]) * (hi[2] - lo[2]));
  // First point of each occupied voxel, in input order (deterministic).
  auto keep = [&](double voxel) {
    std::unordered_set<std::uint64_t> seen;
    std::vector<std::size_t> kept;
    const double inv = 1.0 / voxel;
    for (std::size_t i = 0; i < total; ++i) {
      std::uint64_t key = 0;
      for (int c = 0; c < 3; ++c) {
        const double v = std::isfinite(xyz[i * 3 + c]) ? xyz[i * 3 + c] : lo[c];
        key = key * 2097152u + static_cast<std::uint64_t>(std::floor((v - lo[c]) * inv)) % 2097152u;
      }
      if (seen.insert(key).second) kept.push_back(i);
    }
    return kept;
  };
  // The smallest voxel (bisection on a log scale) that keeps at most `limit` points.
  double small = diagonal * 1e-6 + 1e-12, large = diagonal + 1e-6;
  std::vector<std::size_t> best = keep(large);
  for (int step = 0; step < 24 && best.size() < limit; ++step) {
    const double mid = std::sqrt(small * large);
    std::vector<std::size_t> kept = keep(mid);
    if (kept.size() <= limit) {
      large = mid;
      best = std::move(kept);
      if (best.size() * 100 >= limit * 99) break;  // within 1% of the limit: close enough
    } else {
      small = mid;
    }
  }
  return best;
}

InitialField InitializeField(const sdk::SegmentedPointCloud& cloud, const std::vector<sdk::label_t>& classes,
                             int sh_degree, int identity_dim, std::int64_t max_points, std::uint64_t seed) {
  const std::size_t total = cloud.size();
  CCGS_CHECK_INPUT(total > 0, "optimiser: the segmented point cloud is empty");
  CCGS_CHECK_INPUT(cloud.xyz.size() == total * 3 && cloud.rgb.size() == total * 3,
                   "optimiser: segmented point cloud has " << total << " labels but " << cloud.xyz.size() / 3
                                                           << " points and " << cloud.rgb.size() / 3 << " colours");
  CCGS_CHECK_INPUT(!classes.empty(), "optimiser: no classes");
  const std::vector<std::size_t> pick = SpatialSubsample(cloud.xyz, max_points);
  const std::size_t n = pick.size();

  InitialField out;
  sdk::GaussianField& f = out.field;
  f.sh_degree = sh_degree;
  f.identity_dim = identity_dim;
  const int k_sh = sdk::ShCoefficientCount(sh_degree);
  f.means.resize(n * 3);
  f.log_scales.resize(n * 3);
  f.rotations.assign(n * 4, 0.f);
  f.opacity_logits.assign(n, std::log(0.1f / 0.9f));
  f.sh.assign(n * k_sh * 3, 0.f);
  f.identity.resize(n * identity_dim);
  f.labels.resize(n);
  out.targets.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = pick[i];
    for (int c = 0; c < 3; ++c) {
      f.means[i * 3 + c] = cloud.xyz[j * 3 + c];
      f.sh[i * k_sh * 3 + c] = static_cast<float>((cloud.rgb[j * 3 + c] / 255.0 - 0.5) / render::kShC0);
    }
    f.rotations[i * 4] = 1.f;
    f.labels[i] = cloud.labels[j];
    out.targets[i] = ClassIndex(classes, cloud.labels[j]);
    CCGS_CHECK_INPUT(std::isfinite(f.means[i * 3]) && std::isfinite(f.means[i * 3 + 1]) && std::isfinite(f.means[i * 3 + 2]),
                     "optimiser: point " << j << " of the segmented point cloud is not finite");
  }
  // Scale: root of the mean squared distance to the 3 nearest other points.
  const algorithms::PointIndex index(f.means);
  core::ParallelFor(static_cast<std::int64_t>(n), [&](std::int64_t i) {
    std::uint32_t ids[4];
    float d2[4];
    const int found = index.Nearest(f.means.data() + i * 3, 4, ids, d2);
    double sum = 0;
    int used = 0;
    for (int q = 0; q < found; ++q) {
      if (ids[q] == static_cast<std::uint32_t>(i)) continue;
      if (used == 3) break;
      sum += d2[q];
      ++used;
    }
    const double mean = used > 0 ? std::max(sum / used, 1e-7) : 1e-4;
    const float log_scale = static_cast<float>(std::log(std::sqrt(mean)));
    for (int c = 0; c < 3; ++c) f.log_scales[i * 3 + c] = log_scale;
  }, 256);

  // One random unit code per class; each Gaussian starts at its class's code, the classifier's row
  // of class k points along code k.
  const int classes_n = static_cast<int>(classes.size());
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> normal(0.f, 1.f);
  std::vector<float> codes(static_cast<std::size_t>(classes_n) * identity_dim);
  for (int k = 0; k < classes_n; ++k) {
    double norm = 0;
    for (int d = 0; d < identity_dim; ++d) {
      const float v = normal(rng);
      codes[k * identity_dim + d] = v;
      norm += v * v;
    }
    const float inv = static_cast<float>(1.0 / std::sqrt(std::max(norm, 1e-12)));
    for (int d = 0; d < identity_dim; ++d) codes[k * identity_dim + d] *= inv;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const int k = out.targets[i];
    for (int d = 0; d < identity_dim; ++d) {
      f.identity[i * identity_dim + d] = k >= 0 ? codes[k * identity_dim + d] : 0.f;
    }
  }
  out.classifier.dim = identity_dim;
  out.classifier.classes = classes_n;
  out.classifier.weights.resize(codes.size());
  for (std::size_t j = 0; j < codes.size(); ++j) out.classifier.weights[j] = 10.f * codes[j];
  out.classifier.bias.assign(classes_n, 0.f);
  return out;
}

sdk::SegmentedPointCloud CloudFromFrames(std::span<const sdk::Frame> frames, std::span<const sdk::MaskSet> masks,
                                         std::int64_t max_points) {
  std::int64_t valid = 0;
  for (const auto& f : frames) {
    for (float z : f.depth.pixels) valid += z > 0 ? 1 : 0;
  }
  CCGS_CHECK_INPUT(valid > 0, "optimiser: the segmented point cloud is empty and no frame has depth to build one from");
  const int stride = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(valid) / std::max<std::int64_t>(1, max_points)))));
  sdk::SegmentedPointCloud cloud;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const sdk::Frame& f = frames[i];
    if (f.depth.empty()) continue;
    const sdk::Camera& dc = f.depth_camera.width > 0 ? f.depth_camera : f.camera;
    const auto& m = f.camera.cam_to_world;
    const double sx = static_cast<double>(f.rgb.width) / f.depth.width, sy = static_cast<double>(f.rgb.height) / f.depth.height;
    for (int v = 0; v < f.depth.height; v += stride) {
      for (int u = 0; u < f.depth.width; u += stride) {
        const float z = f.depth.at(u, v)[0];
        if (!(z > 0)) continue;
        const double xc = (u - dc.cx) / dc.fx * z, yc = (v - dc.cy) / dc.fy * z;
        for (int r = 0; r < 3; ++r) {
          cloud.xyz.push_back(static_cast<float>(m[r * 4] * xc + m[r * 4 + 1] * yc + m[r * 4 + 2] * z + m[r * 4 + 3]));
        }
        const int pu = std::min(f.rgb.width - 1, static_cast<int>(u * sx)), pv = std::min(f.rgb.height - 1, static_cast<int>(v * sy));
        for (int c = 0; c < 3; ++c) cloud.rgb.push_back(f.rgb.at(pu, pv)[c]);
        cloud.labels.push_back(i < masks.size() && !masks[i].labels.empty() ? masks[i].labels.at(pu, pv)[0] : sdk::kNoObject);
      }
    }
  }
  return cloud;
}

double SceneExtent(std::span<const sdk::Frame> frames, const std::vector<float>& xyz) {
  double radius = 0;
  if (frames.size() >= 2) {
    double mean[3] = {0, 0, 0};
    for (const auto& f : frames) {
      for (int c = 0; c < 3; ++c) mean[c] += f.camera.cam_to_world[c * 4 + 3];
    }
    for (double& m : mean) m /= static_cast<double>(frames.size());
    for (const auto& f : frames) {
      double d2 = 0;
      for (int c = 0; c < 3; ++c) d2 += std::pow(f.camera.cam_to_world[c * 4 + 3] - mean[c], 2);
      radius = std::max(radius, std::sqrt(d2));
    }
    radius *= 1.1;
  }
  if (radius < 1e-6 && xyz.size() >= 3) {
    float lo[3] = {xyz[0], xyz[1], xyz[2]}, hi[3] = {xyz[0], xyz[1], xyz[2]};
    for (std::size_t i = 0; i < xyz.size(); i += 3) {
      for (int c = 0; c < 3; ++c) {
        lo[c] = std::min(lo[c], xyz[i + c]);
        hi[c] = std::max(hi[c], xyz[i + c]);
      }
    }
    double d2 = 0;
    for (int c = 0; c < 3; ++c) d2 += std::pow(static_cast<double>(hi[c]) - lo[c], 2);
    radius = 0.5 * std::sqrt(d2);
  }
  return std::max(radius, 1e-3);
}

}  // namespace ccgs::optim
