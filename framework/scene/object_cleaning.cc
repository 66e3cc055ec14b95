#include "framework/scene/object_cleaning.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <sstream>

#include "framework/core/check.h"

namespace ccgs::scene {
namespace {

// Points hashed into cubic cells, sorted by cell: a lookup is a binary search per cell.
class CellGrid {
 public:
  CellGrid(std::span<const float> means, std::span<const std::uint32_t> indices, double cell)
      : means_(means), inverse_(1.0 / cell) {
    entries_.reserve(indices.size());
    for (const std::uint32_t i : indices) entries_.push_back({KeyOf(&means[i * 3]), i});
    std::sort(entries_.begin(), entries_.end());
  }

  // Calls f(index) for every point in the 27 cells around p.
  template <class F>
  void ForNear(const float* p, F&& f) const {
    const std::array<std::int64_t, 3> c = CellOf(p);
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const std::int64_t key = Key(c[0] + dx, c[1] + dy, c[2] + dz);
          auto it = std::lower_bound(entries_.begin(), entries_.end(), std::pair<std::int64_t, std::uint32_t>{key, 0});
          for (; it != entries_.end() && it->first == key; ++it) f(it->second);
        }
      }
    }
  }

 private:
  static constexpr std::int64_t kBias = 1 << 20;
  std::array<std::int64_t, 3> CellOf(const float* p) const {
    std::array<std::int64_t, 3> c;
    for (int a = 0; a < 3; ++a) {
      c[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(p[a] * inverse_)), -kBias + 2, kBias - 2);
    }
    return c;
  }
  static std::int64_t Key(std::int64_t x, std::int64_t y, std::int64_t z) {
    return ((x + kBias) << 42) | ((y + kBias) << 21) | (z + kBias);
  }
  std::int64_t KeyOf(const float* p) const {
    const auto c = CellOf(p);
    return Key(c[0], c[1], c[2]);
  }

  std::span<const float> means_;
  double inverse_;
  std::vector<std::pair<std::int64_t, std::uint32_t>> entries_;
};

double SquaredDistance(const float* a, const float* b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

std::uint32_t Find(std::vector<std::uint32_t>& parent, std::uint32_t i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

void CleanOptions::Check() const {
  CCGS_CHECK_INPUT(radius >= 0 && std::isfinite(radius), "clean: radius must be >= 0 (0: from the spacing), got " << radius);
  CCGS_CHECK_INPUT(radius_factor > 0 && std::isfinite(radius_factor), "clean: radius_factor must be > 0, got " << radius_factor);
  CCGS_CHECK_INPUT(max_fraction > 0 && max_fraction < 1, "clean: max_fraction must be in (0, 1), got " << max_fraction);
  CCGS_CHECK_INPUT(min_distance >= 0 && std::isfinite(min_distance),
                   "clean: min_distance must be >= 0 (0: from the spacing), got " << min_distance);
  CCGS_CHECK_INPUT(far_factor > 0 && std::isfinite(far_factor), "clean: far_factor must be > 0, got " << far_factor);
}

std::string CleanSummary::Brief() const {
  std::ostringstream out;
  std::size_t changed = 0;
  for (const ObjectCleaning& o : objects) changed += o.moved > 0;
  out << "moved " << moved << " Gaussians of " << changed << " objects (radius " << radius << ", strays beyond "
      << min_distance << ")";
  for (const ObjectCleaning& o : objects) {
    if (o.moved == 0) continue;
    out << "; object " << o.id << ": " << o.moved << " of " << o.gaussians << " (";
    bool first = true;
    for (const auto& [label, count] : o.moved_to) {
      out << (first ? "" : ", ") << "to " << (label == sdk::kNoObject ? std::string("unlabelled") : std::to_string(label))
          << " " << count;
      first = false;
    }
    out << ")";
  }
  return out.str();
}

double FieldSpacing(std::span<const float> means) {
  const std::size_t n = means.size() / 3;
  if (n < 2) return 0;
  std::array<float, 3> lo = {1e30f, 1e30f, 1e30f}, hi = {-1e30f, -1e30f, -1e30f};
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], means[i * 3 + a]), hi[a] = std::max(hi[a], means[i * 3 + a]);
  }
  const double diagonal = std::sqrt(SquaredDistance(lo.data(), hi.data()));
  if (!(diagonal > 0)) return 0;
  // Cells larger than a typical neighbour distance of points on surfaces (which are denser than
  // the box's volume would say), so the nearest neighbour is within the 27 cells around a point.
  const double cell = diagonal / std::cbrt(static_cast<double>(n));
  std::vector<std::uint32_t> all(n);
  std::iota(all.begin(), all.end(), 0u);
  const CellGrid grid(means, all, cell);
  const std::size_t step = std::max<std::size_t>(1, n / 20000);
  std::vector<double> nearest;
  for (std::size_t i = 0; i < n; i += step) {
    double best = cell * cell;
    grid.ForNear(&means[i * 3], [&](std::uint32_t j) {
      if (j != i) best = std::min(best, SquaredDistance(&means[i * 3], &means[j * 3]));
    });
    nearest.push_back(std::sqrt(best));
  }
  std::nth_element(nearest.begin(), nearest.begin() + nearest.size() / 2, nearest.end());
  return nearest[nearest.size() / 2];
}

std::vector<std::vector<std::uint32_t>> SpatialClusters(std::span<const float> means,
                                                        std::span<const std::uint32_t> indices, double radius) {
  CCGS_CHECK(radius > 0, "SpatialClusters: the radius must be > 0, got " << radius);
  const std::size_t n = indices.size();
  std::vector<std::uint32_t> local(n);
  std::iota(local.begin(), local.end(), 0u);
  // The grid holds positions into `indices`, through a copy of their centres.
  std::vector<float> xyz(n * 3);
  for (std::size_t k = 0; k < n; ++k) std::copy_n(&means[indices[k] * 3], 3, &xyz[k * 3]);
  const CellGrid grid(xyz, local, radius);
  std::vector<std::uint32_t> parent(local);
  const double r2 = radius * radius;
  for (std::uint32_t k = 0; k < n; ++k) {
    grid.ForNear(&xyz[k * 3], [&](std::uint32_t j) {
      if (j <= k || SquaredDistance(&xyz[k * 3], &xyz[j * 3]) >= r2) return;
      const std::uint32_t a = Find(parent, k), b = Find(parent, j);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    });
  }
  std::vector<std::vector<std::uint32_t>> clusters;
  std::vector<std::int64_t> cluster_of(n, -1);
  for (std::uint32_t k = 0; k < n; ++k) {
    const std::uint32_t root = Find(parent, k);
    if (cluster_of[root] < 0) cluster_of[root] = static_cast<std::int64_t>(clusters.size()), clusters.emplace_back();
    clusters[cluster_of[root]].push_back(indices[k]);
  }
  for (auto& c : clusters) std::sort(c.begin(), c.end());
  std::stable_sort(clusters.begin(), clusters.end(), [](const auto& a, const auto& b) {
    return a.size() != b.size() ? a.size() > b.size() : a.front() < b.front();
  });
  return clusters;
}

CleanSummary CleanObjectLabels(sdk::GaussianField& field, const CleanOptions& options) {
  options.Check();
  CleanSummary summary;
  const std::span<const float> means(field.means);
  summary.spacing = FieldSpacing(means);
  summary.radius = options.radius > 0 ? options.radius : options.radius_factor * summary.spacing;
  summary.min_distance = options.min_distance > 0 ? options.min_distance : options.far_factor * summary.spacing;
  std::map<sdk::label_t, std::vector<std::uint32_t>> by_label;
  for (std::uint32_t i = 0; i < field.labels.size(); ++i) by_label[field.labels[i]].push_back(i);
  if (!(summary.radius > 0) || !(summary.min_distance > 0)) {
    for (const auto& [id, members] : by_label) {
      if (id != sdk::kNoObject) summary.objects.push_back({id, members.size(), members.empty() ? 0u : 1u, members.size(), 0, {}});
    }
    return summary;
  }
  std::vector<std::uint32_t> all(field.size());
  std::iota(all.begin(), all.end(), 0u);
  const CellGrid everything(means, all, summary.radius);
  const double r2 = summary.radius * summary.radius, far2 = summary.min_distance * summary.min_distance;
  std::vector<std::pair<std::uint32_t, sdk::label_t>> relabel;  // applied after every decision
  for (const auto& [object_id, members] : by_label) {
    const sdk::label_t id = object_id;  // a copy: lambdas below use it (clang 14 cannot capture a binding)
    if (id == sdk::kNoObject) continue;
    ObjectCleaning report;
    report.id = id;
    report.gaussians = members.size();
    const auto clusters = SpatialClusters(means, members, summary.radius);
    report.clusters = clusters.size();
    report.main_body = clusters.front().size();
    if (clusters.size() > 1) {
      const CellGrid body(means, clusters.front(), summary.min_distance);
      for (std::size_t c = 1; c < clusters.size(); ++c) {
        const auto& cluster = clusters[c];
        if (static_cast<double>(cluster.size()) > options.max_fraction * static_cast<double>(report.main_body)) continue;
        bool near_body = false;
        for (const std::uint32_t i : cluster) {
          body.ForNear(&means[i * 3], [&](std::uint32_t j) {
            near_body = near_body || SquaredDistance(&means[i * 3], &means[j * 3]) < far2;
          });
          if (near_body) break;
        }
        if (near_body) continue;
        // The surrounding object: the other labels' Gaussians within the radius vote.
        std::map<sdk::label_t, std::size_t> votes;
        for (const std::uint32_t i : cluster) {
          everything.ForNear(&means[i * 3], [&](std::uint32_t j) {
            if (field.labels[j] != id && SquaredDistance(&means[i * 3], &means[j * 3]) < r2) ++votes[field.labels[j]];
          });
        }
        sdk::label_t target = sdk::kNoObject;
        std::size_t best = 0;
        for (const auto& [label, count] : votes) {
          if (count > best) best = count, target = label;
        }
        for (const std::uint32_t i : cluster) relabel.push_back({i, target});
        report.moved += cluster.size();
        report.moved_to[target] += cluster.size();
      }
    }
    summary.moved += report.moved;
    summary.objects.push_back(std::move(report));
  }
  for (const auto& [i, label] : relabel) field.labels[i] = label;
  return summary;
}

}  // namespace ccgs::scene
