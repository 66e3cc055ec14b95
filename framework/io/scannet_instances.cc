#include "framework/io/scannet_instances.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <unordered_map>
#include <vector>

#include "framework/core/check.h"
#include "framework/io/ply.h"

namespace ccgs::io {
namespace fs = std::filesystem;

namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() > suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

nlohmann::json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  CCGS_CHECK_INPUT(in, path.string() << ": cannot open the file");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path.string() + ": not valid JSON: " + e.what());
  }
}

const nlohmann::json& Key(const nlohmann::json& j, const char* key, const fs::path& path) {
  CCGS_CHECK_INPUT(j.is_object() && j.contains(key) && j[key].is_array(),
                   path.string() << ": needs the array '" << key << "'");
  return j[key];
}

}  // namespace

bool FindScanNetInstanceFiles(const fs::path& dir, ScanNetInstanceFiles* files) {
  std::error_code ec;
  ScanNetInstanceFiles found;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (EndsWith(name, "_vh_clean_2.0.010000.segs.json")) found.segments = entry.path();
    else if (EndsWith(name, "_vh_clean_2.ply")) found.mesh = entry.path();
    else if (EndsWith(name, ".aggregation.json") && !EndsWith(name, "_vh_clean.aggregation.json")) {
      found.aggregation = entry.path();  // the _vh_clean one annotates the high-resolution mesh
    }
  }
  if (found.mesh.empty() || found.segments.empty() || found.aggregation.empty()) return false;
  *files = found;
  return true;
}

sdk::SegmentedPointCloud ReadScanNetInstances(const ScanNetInstanceFiles& files) {
  const PlyData ply = ReadPly(files.mesh);
  const PlyElement& vertex = ply.Element("vertex");
  const std::size_t n = vertex.rows();
  sdk::SegmentedPointCloud cloud = PointCloudFromVertices(vertex);

  const nlohmann::json segments = ReadJson(files.segments);
  const nlohmann::json& seg_indices = Key(segments, "segIndices", files.segments);
  CCGS_CHECK_INPUT(seg_indices.size() == n, files.segments.string() << ": " << seg_indices.size()
                                                                    << " segment indices for the " << n
                                                                    << " vertices of " << files.mesh.string());
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> segment_vertices;
  for (std::size_t i = 0; i < n; ++i) {
    CCGS_CHECK_INPUT(seg_indices[i].is_number_integer(),
                     files.segments.string() << ": segIndices[" << i << "] is not an integer");
    segment_vertices[seg_indices[i].get<std::int64_t>()].push_back(static_cast<std::uint32_t>(i));
  }

  cloud.labels.assign(n, sdk::kNoObject);
  const nlohmann::json aggregation = ReadJson(files.aggregation);
  const nlohmann::json& groups = Key(aggregation, "segGroups", files.aggregation);
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const nlohmann::json& group = groups[g];
    CCGS_CHECK_INPUT(group.is_object() && group.contains("objectId") && group["objectId"].is_number_integer() &&
                         group.contains("segments") && group["segments"].is_array(),
                     files.aggregation.string() << ": segGroups[" << g << "] needs an integer 'objectId' and a "
                                                << "'segments' array");
    const std::int64_t object = group["objectId"].get<std::int64_t>();
    CCGS_CHECK_INPUT(object >= 0 && object < sdk::kMaxLabel,
                     files.aggregation.string() << ": segGroups[" << g << "] objectId " << object << " is out of range");
    for (const auto& segment : group["segments"]) {
      CCGS_CHECK_INPUT(segment.is_number_integer(),
                       files.aggregation.string() << ": segGroups[" << g << "] lists a segment that is not an integer");
      const auto it = segment_vertices.find(segment.get<std::int64_t>());
      CCGS_CHECK_INPUT(it != segment_vertices.end(), files.aggregation.string()
                                                         << ": segGroups[" << g << "] names segment "
                                                         << segment.get<std::int64_t>() << ", which no vertex of "
                                                         << files.segments.string() << " has");
      for (std::uint32_t v : it->second) cloud.labels[v] = static_cast<sdk::label_t>(object + 1);
    }
  }
  return cloud;
}

}  // namespace ccgs::io
