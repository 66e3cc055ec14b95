#include "plugins/association/surface_prior.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <unordered_set>

namespace ccgs::association {
namespace {

std::uint64_t CellKey(const std::array<std::int64_t, 3>& c) {
  // 21 bits per axis, as VoxelKey: the field's coordinates fit.
  constexpr std::int64_t kBias = 1 << 20;
  return (static_cast<std::uint64_t>(c[0] + kBias) << 42) | (static_cast<std::uint64_t>(c[1] + kBias) << 21) |
         static_cast<std::uint64_t>(c[2] + kBias);
}

}  // namespace

SurfacePrior::SurfacePrior(const LabelField& field, const LabelUnion& merges, const std::vector<sdk::label_t>& ids)
    : voxel_(field.voxel_size()) {
  std::unordered_map<sdk::label_t, std::vector<float>> centres;
  for (sdk::label_t id : ids) centres[id];
  field.ForEachLabelledVoxel(merges, [&](sdk::label_t label, const float* xyz) {
    const auto it = centres.find(label);
    if (it != centres.end()) it->second.insert(it->second.end(), xyz, xyz + 3);
  });
  for (auto& [id, xyz] : centres) {
    Surface& s = surfaces_[id];
    const std::size_t n = xyz.size() / 3;
    if (n < static_cast<std::size_t>(kMinVoxels)) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < n; ++i) mean += Eigen::Vector3d(xyz[i * 3], xyz[i * 3 + 1], xyz[i * 3 + 2]);
    mean /= static_cast<double>(n);
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d d = Eigen::Vector3d(xyz[i * 3], xyz[i * 3 + 1], xyz[i * 3 + 2]) - mean;
      covariance += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
    if (solver.info() != Eigen::Success) continue;
    const Eigen::Vector3d normal = solver.eigenvectors().col(0);  // smallest eigenvalue first
    std::size_t near = 0;
    for (std::size_t i = 0; i < n; ++i) {
      near += std::abs(normal.dot(Eigen::Vector3d(xyz[i * 3], xyz[i * 3 + 1], xyz[i * 3 + 2]) - mean)) <= 0.5 * voxel_;
    }
    s.flat = normal.allFinite() && near >= 0.9 * static_cast<double>(n);
    if (!s.flat) continue;
    for (int k = 0; k < 3; ++k) s.normal[k] = normal[k], s.centre[k] = mean[k];
    s.cells.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      s.cells.push_back({static_cast<std::int64_t>(std::floor(xyz[i * 3] / voxel_)),
                         static_cast<std::int64_t>(std::floor(xyz[i * 3 + 1] / voxel_)),
                         static_cast<std::int64_t>(std::floor(xyz[i * 3 + 2] / voxel_))});
    }
  }
}

bool SurfacePrior::CoplanarNeighbours(sdk::label_t a, sdk::label_t b) const {
  const auto ia = surfaces_.find(a), ib = surfaces_.find(b);
  if (ia == surfaces_.end() || ib == surfaces_.end() || !ia->second.flat || !ib->second.flat) return false;
  const Surface& sa = ia->second;
  const Surface& sb = ib->second;
  const double cos_angle = std::abs(sa.normal[0] * sb.normal[0] + sa.normal[1] * sb.normal[1] + sa.normal[2] * sb.normal[2]);
  if (cos_angle < std::cos(10.0 * M_PI / 180.0)) return false;
  auto off_plane = [](const Surface& plane, const Surface& other) {
    double d = 0;
    for (int k = 0; k < 3; ++k) d += plane.normal[k] * (other.centre[k] - plane.centre[k]);
    return std::abs(d);
  };
  if (off_plane(sa, sb) > voxel_ || off_plane(sb, sa) > voxel_) return false;
  const Surface& small = sa.cells.size() <= sb.cells.size() ? sa : sb;
  const Surface& large = &small == &sa ? sb : sa;
  std::unordered_set<std::uint64_t> cells;
  cells.reserve(large.cells.size());
  for (const auto& c : large.cells) cells.insert(CellKey(c));
  for (const auto& c : small.cells) {
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          if (cells.count(CellKey({c[0] + dx, c[1] + dy, c[2] + dz}))) return true;
        }
      }
    }
  }
  return false;
}

}  // namespace ccgs::association
