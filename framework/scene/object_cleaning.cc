#include "framework/scene/object_cleaning.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <sstream>

#include "framework/algorithms/point_index.h"
#include "framework/core/check.h"
#include "framework/core/parallel_for.h"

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

// The neighbourhood vote (CleanOptions::neighbours): each Gaussian's new label, decided on the
// labels as they are.
std::vector<sdk::label_t> NeighbourhoodVote(std::span<const float> means, std::span<const sdk::label_t> labels,
                                            int neighbours, double radius) {
  const std::size_t n = labels.size();
  std::vector<sdk::label_t> voted(labels.begin(), labels.end());
  if (neighbours <= 1 || n < 2) return voted;
  const algorithms::PointIndex index(means);
  const int k = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(neighbours), n));
  const float r2 = static_cast<float>(radius * radius);
  core::ParallelForRange(static_cast<std::int64_t>(n), 1024, [&](std::int64_t begin, std::int64_t end) {
    std::vector<std::uint32_t> near(static_cast<std::size_t>(k));
    std::vector<float> d2(static_cast<std::size_t>(k));
    std::vector<std::pair<sdk::label_t, int>> counts;
    for (std::int64_t i = begin; i < end; ++i) {
      const int found = index.Nearest(&means[static_cast<std::size_t>(i) * 3], k, near.data(), d2.data());
      counts.clear();
      for (int j = 0; j < found; ++j) {
        if (d2[static_cast<std::size_t>(j)] > r2) break;  // closest first: the rest are farther
        const sdk::label_t label = labels[near[static_cast<std::size_t>(j)]];
        auto it = std::find_if(counts.begin(), counts.end(), [&](const auto& c) { return c.first == label; });
        if (it == counts.end()) {
          counts.push_back({label, 1});
        } else {
          ++it->second;
        }
      }
      const sdk::label_t own = labels[static_cast<std::size_t>(i)];
      sdk::label_t best = own;
      int best_count = 0;
      for (const auto& [label, count] : counts) {
        if (label == own) best_count = count;
      }
      for (const auto& [label, count] : counts) {
        if (label == own) continue;
        if (count > best_count || (count == best_count && best != own && label < best)) best = label, best_count = count;
      }
      voted[static_cast<std::size_t>(i)] = best;
    }
  });
  return voted;
}

}  // namespace

void CleanOptions::Check() const {
  CCGS_CHECK_INPUT(neighbours >= 0 && neighbours <= 256, "clean: neighbours must be in 0..256, got " << neighbours);
  CCGS_CHECK_INPUT(radius >= 0 && std::isfinite(radius), "clean: radius must be >= 0 (0: from the spacing), got " << radius);
  CCGS_CHECK_INPUT(radius_factor > 0 && std::isfinite(radius_factor), "clean: radius_factor must be > 0, got " << radius_factor);
  CCGS_CHECK_INPUT(max_fraction > 0 && max_fraction < 1, "clean: max_fraction must be in (0, 1), got " << max_fraction);
  CCGS_CHECK_INPUT(min_distance >= 0 && std::isfinite(min_distance),
                   "clean: min_distance must be >= 0 (0: from the spacing), got " << min_distance);
  CCGS_CHECK_INPUT(far_factor > 0 && std::isfinite(far_factor), "clean: far_factor must be > 0, got " << far_factor);
  CCGS_CHECK_INPUT(tiny_fraction >= 0 && tiny_fraction < 1, "clean: tiny_fraction must be in [0, 1), got " << tiny_fraction);
}

std::string CleanSummary::Brief() const {
  std::ostringstream out;
  std::size_t changed = 0;
  for (const ObjectCleaning& o : objects) changed += o.moved > 0;
  out << "moved " << moved << " Gaussians of " << changed << " objects (" << voted << " by their neighbours' labels; radius "
      << radius << ", strays beyond " << min_distance << ")";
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
  summary.spacing = algorithms::MedianSpacing(means);
  summary.radius = options.radius > 0 ? options.radius : options.radius_factor * summary.spacing;
  summary.min_distance = options.min_distance > 0 ? options.min_distance : options.far_factor * summary.spacing;
  const std::vector<sdk::label_t> original = field.labels;
  std::map<sdk::label_t, std::size_t> original_count;
  for (const sdk::label_t label : original) ++original_count[label];
  if (!(summary.radius > 0) || !(summary.min_distance > 0)) {
    for (const auto& [id, count] : original_count) {
      if (id != sdk::kNoObject) summary.objects.push_back({id, count, 1u, count, 0, 0, {}});
    }
    return summary;
  }
  // Step 1, the neighbourhood vote; the strays are then found among the voted labels.
  const std::vector<sdk::label_t> voted = NeighbourhoodVote(means, original, options.neighbours, summary.radius);
  std::map<sdk::label_t, std::vector<std::uint32_t>> by_label;
  for (std::uint32_t i = 0; i < voted.size(); ++i) by_label[voted[i]].push_back(i);
  std::vector<sdk::label_t> cleaned = voted;
  std::vector<std::uint32_t> all(field.size());
  std::iota(all.begin(), all.end(), 0u);
  const CellGrid everything(means, all, summary.radius);
  const double r2 = summary.radius * summary.radius, far2 = summary.min_distance * summary.min_distance;
  std::map<sdk::label_t, ObjectCleaning> reports;
  for (const auto& [id, count] : original_count) {
    if (id != sdk::kNoObject) reports[id].id = id, reports[id].gaussians = count;
  }
  for (const auto& [object_id, members] : by_label) {
    const sdk::label_t id = object_id;  // a copy: lambdas below use it (clang 14 cannot capture a binding)
    if (id == sdk::kNoObject) continue;
    ObjectCleaning& report = reports[id];
    report.id = id;
    // Sparse objects (a lifted field's bookshelf, a rarely seen ceiling) link over their own spacing.
    std::vector<float> own(members.size() * 3);
    for (std::size_t k = 0; k < members.size(); ++k) std::copy_n(&means[members[k] * 3], 3, &own[k * 3]);
    const double radius = std::max(summary.radius, options.radius > 0 ? 0.0 : options.radius_factor * algorithms::MedianSpacing(own));
    const auto clusters = SpatialClusters(means, members, radius);
    report.clusters = clusters.size();
    report.main_body = clusters.front().size();
    if (clusters.size() < 2) continue;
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
      // The surrounding object: the Gaussians within the radius vote, the stray's own among them.
      std::map<sdk::label_t, std::size_t> votes;
      for (const std::uint32_t i : cluster) {
        everything.ForNear(&means[i * 3], [&](std::uint32_t j) {
          if (j != i && SquaredDistance(&means[i * 3], &means[j * 3]) < r2) ++votes[voted[j]];
        });
      }
      sdk::label_t target = id;
      std::size_t best = votes[id];
      for (const auto& [label, count] : votes) {
        if (label != id && count > best) best = count, target = label;
      }
      if (target == id) {
        if (static_cast<double>(cluster.size()) > options.tiny_fraction * static_cast<double>(report.main_body)) continue;
        target = sdk::kNoObject;
      }
      for (const std::uint32_t i : cluster) cleaned[i] = target;
    }
  }
  // What changed, by the label each Gaussian had.
  for (std::size_t i = 0; i < original.size(); ++i) {
    if (cleaned[i] == original[i]) continue;
    ++summary.moved;
    summary.voted += voted[i] != original[i];
    if (original[i] == sdk::kNoObject) continue;
    ObjectCleaning& report = reports[original[i]];
    ++report.moved;
    report.voted_away += voted[i] != original[i];
    ++report.moved_to[cleaned[i]];
  }
  for (auto& [id, report] : reports) summary.objects.push_back(std::move(report));
  field.labels = std::move(cleaned);
  return summary;
}

}  // namespace ccgs::scene
