#include "framework/io/instance_ground_truth.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "framework/core/check.h"
#include "framework/io/ply.h"

namespace ccgs::io {
namespace fs = std::filesystem;

namespace {

// Per-vertex majority of the face ids around each vertex. Votes are (vertex, id) pairs sorted so
// that each vertex's votes, and within them each id's, are consecutive: one pass counts them.
std::vector<sdk::label_t> VertexLabelsFromFaces(const PlyElement& face, std::size_t vertex_count,
                                                const fs::path& path) {
  const PlyProperty& indices =
      face.Has("vertex_indices") ? face.Property("vertex_indices") : face.Property("vertex_index");
  CCGS_CHECK_INPUT(indices.is_list, path.string() << ": face property '" << indices.name << "' is not a list");
  const std::vector<double> object_ids = face.GetDouble("object_id");
  const std::vector<double> corners = face.GetDouble(indices.name);  // every row's items, concatenated

  CCGS_CHECK_INPUT(vertex_count <= 0xffffffffu, path.string() << ": " << vertex_count << " vertices (at most 2^32 - 1)");
  std::vector<std::uint64_t> votes;
  votes.reserve(corners.size());
  for (std::size_t f = 0; f < face.rows(); ++f) {
    const double id = object_ids[f];
    CCGS_CHECK_INPUT(id == std::floor(id) && id < sdk::kMaxLabel,
                     path.string() << ": face " << f << " has object_id " << id
                                   << " (an integer below " << sdk::kMaxLabel << " is needed)");
    if (id < 0) continue;  // unannotated faces vote for nothing
    for (std::uint32_t k = indices.offsets[f]; k < indices.offsets[f + 1]; ++k) {
      const double v = corners[k];
      CCGS_CHECK_INPUT(v >= 0 && v < static_cast<double>(vertex_count) && v == std::floor(v),
                       path.string() << ": face " << f << " names vertex " << v << " of " << vertex_count);
      votes.push_back(static_cast<std::uint64_t>(v) << 32 | static_cast<std::uint64_t>(id));
    }
  }
  std::sort(votes.begin(), votes.end());
  std::vector<sdk::label_t> labels(vertex_count, sdk::kNoObject);
  std::vector<std::size_t> best_count(vertex_count, 0);
  for (std::size_t i = 0; i < votes.size();) {
    std::size_t j = i;
    while (j < votes.size() && votes[j] == votes[i]) ++j;
    const std::size_t v = votes[i] >> 32;
    if (j - i > best_count[v]) {  // ascending ids: a later id must beat, not tie, the count
      best_count[v] = j - i;
      labels[v] = static_cast<sdk::label_t>(votes[i] & 0xffffffffu);
    }
    i = j;
  }
  return labels;
}

}  // namespace

sdk::SegmentedPointCloud ReadInstanceGroundTruthPly(const fs::path& path) {
  const PlyData ply = ReadPly(path);
  CCGS_CHECK_INPUT(ply.Has("vertex"), path.string() << ": no vertex element (not a point cloud or mesh)");
  const PlyElement& vertex = ply.Element("vertex");
  sdk::SegmentedPointCloud cloud = PointCloudFromVertices(vertex);
  if (vertex.Has("label")) return cloud;
  const bool face_ids = ply.Has("face") && ply.Element("face").Has("object_id");
  CCGS_CHECK_INPUT(face_ids, path.string() << ": neither a vertex 'label' nor a face 'object_id' property "
                                           << "(instance ground truth needs one of them)");
  cloud.labels = VertexLabelsFromFaces(ply.Element("face"), vertex.rows(), path);
  return cloud;
}

fs::path FindReplicaInstanceMesh(const fs::path& sequence_dir) {
  std::error_code ec;
  fs::path dir = fs::absolute(sequence_dir, ec);
  for (int up = 0; up < 3 && !dir.empty(); ++up) {
    const fs::path mesh = dir / "habitat" / "mesh_semantic.ply";
    if (fs::is_regular_file(mesh, ec)) return mesh;
    if (dir == dir.parent_path()) break;
    dir = dir.parent_path();
  }
  return {};
}

}  // namespace ccgs::io
