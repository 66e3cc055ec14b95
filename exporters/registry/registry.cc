#include "exporters/registry/registry.h"

#include <nlohmann/json.hpp>
#include <algorithm>
#include <sstream>

#include "exporters/gltf/gltf_exporter.h"
#include "exporters/mesh/mesh_exporter.h"
#include "exporters/ply_splat/ply_splat_exporter.h"
#include "exporters/pointcloud/pointcloud_exporter.h"
#include "exporters/sog/sog_exporter.h"
#include "exporters/spz/spz_exporter.h"
#include "exporters/common/frame.h"
#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/timer.h"

namespace ccgs::exporters {
namespace fs = std::filesystem;
using nlohmann::json;

void ExporterRegistry::Register(std::unique_ptr<Exporter> exporter) {
  CCGS_CHECK(exporter, "ExporterRegistry::Register: null exporter");
  CCGS_CHECK(!Find(exporter->name()), "exporter '" << exporter->name() << "' is registered twice");
  exporters_.push_back(std::move(exporter));
}

const Exporter* ExporterRegistry::Find(const std::string& name) const {
  for (const auto& e : exporters_) {
    if (e->name() == name) return e.get();
  }
  return nullptr;
}

const Exporter& ExporterRegistry::Get(const std::string& key) const {
  if (const Exporter* e = Find(key)) return *e;
  const std::string ext = !key.empty() && key[0] == '.' ? key.substr(1) : key;
  for (const auto& e : exporters_) {
    const auto exts = e->extensions();
    if (std::find(exts.begin(), exts.end(), ext) != exts.end()) return *e;
  }
  std::ostringstream names;
  for (const auto& e : exporters_) names << "\n  " << e->name() << "  " << e->description();
  CCGS_CHECK_INPUT(false, "unknown export format '" << key << "'; the formats are:" << names.str());
  return *exporters_.front();
}

std::vector<const Exporter*> ExporterRegistry::exporters() const {
  std::vector<const Exporter*> out;
  for (const auto& e : exporters_) out.push_back(e.get());
  return out;
}

const ExporterRegistry& BuiltinExporters() {
  static const ExporterRegistry registry = [] {
    ExporterRegistry r;
    r.Register(MakePlySplatExporter());
    r.Register(MakeGlbExporter());
    r.Register(MakeGltfExporter());
    r.Register(MakeCloudPlyExporter());
    r.Register(MakePcdExporter());
    r.Register(MakeSpzExporter());
    r.Register(MakeSogExporter());
    r.Register(MakeMeshExporter());
    return r;
  }();
  return registry;
}

ExportSummary ExportScene(const scene::SceneGraph& scene, const std::vector<std::string>& formats,
                          const ExportOptions& options, const ExporterRegistry& registry) {
  options.Check();
  CCGS_CHECK_INPUT(scene.field().size() > 0, "export: the field is empty (no Gaussians), nothing to export");
  CCGS_CHECK_INPUT(!formats.empty(), "export: no format given");
  std::vector<const Exporter*> chosen;
  for (const std::string& f : formats) {
    if (f == "all") {
      for (const Exporter* e : registry.exporters()) {
        if (e->name() != "mesh" && e->name() != "gltf" && std::find(chosen.begin(), chosen.end(), e) == chosen.end()) chosen.push_back(e);
      }
      continue;
    }
    const Exporter* e = &registry.Get(f);
    if (std::find(chosen.begin(), chosen.end(), e) == chosen.end()) chosen.push_back(e);
  }
  core::EnsureWritableDirectory(options.out_dir);
  ExportSummary summary;
  for (const Exporter* e : chosen) {
    const core::Timer timer;
    auto files = e->Export(scene, options);
    summary.seconds.emplace_back(e->name(), timer.Seconds());
    summary.files.insert(summary.files.end(), files.begin(), files.end());
  }
  summary.objects_json = options.out_dir / "objects.json";
  WriteObjectsJson(summary.objects_json, scene, summary.files);
  return summary;
}

void WriteObjectsJson(const fs::path& path, const scene::SceneGraph& scene, const std::vector<ExportedFile>& files) {
  const fs::path dir = path.parent_path();
  auto files_of = [&](sdk::label_t id, bool whole_scene) {
    json list = json::array();
    for (const auto& f : files) {
      if (f.whole_scene == whole_scene && (whole_scene || f.object == id)) {
        list.push_back({{"format", f.format}, {"path", fs::relative(f.path, dir).generic_string()}});
      }
    }
    return list;
  };
  // The object's place in the whole-scene files that group Gaussians by object.
  auto ranges_of = [&](sdk::label_t id) {
    json list = json::array();
    for (const auto& f : files) {
      for (const auto& r : f.ranges) {
        if (r.object == id) {
          list.push_back({{"format", f.format}, {"path", fs::relative(f.path, dir).generic_string()},
                          {"first", r.first}, {"count", r.count}});
        }
      }
    }
    return list;
  };
  auto node_json = [&](const scene::ObjectNode& node) {
    return json{{"id", node.id},
                {"name", node.name},
                {"class", node.class_name.empty() ? json(nullptr) : json(node.class_name)},
                {"color", node.color},
                {"bbox", {{"min", node.body.min}, {"max", node.body.max}}},
                {"bbox_all", {{"min", node.bounds.min}, {"max", node.bounds.max}}},
                {"gaussians", node.count()},
                {"files", files_of(node.id, false)},
                {"ranges", ranges_of(node.id)}};
  };
  json objects = json::array();
  for (const auto& node : scene.objects()) objects.push_back(node_json(node));
  const json doc = {{"format", "ccgs-objects"},
                    {"version", 1},
                    {"scene", {{"name", scene.name()},
                               {"gaussians", scene.field().size()},
                               {"sh_degree", scene.field().sh_degree},
                               {"unlabelled_gaussians", scene.unlabelled().count()},
                               {"unlabelled_ranges", ranges_of(sdk::kNoObject)},
                               {"up", {{"axis", scene.up().Name()}, {"vector", scene.up().up}, {"source", scene.up().source}}},
                               {"frame", "boxes are in field axes, whose world up is " + scene.up().Name() +
                                             "; PLY splats, point clouds and SOG keep the field axes; glTF (splats and "
                                             "meshes), SPZ and OBJ/PLY/STL meshes are +Y up: " +
                                             ExportFrame(scene.up(), scene.field().sh_degree).Description() +
                                             " (glTF with --no-y-up keeps the field axes, meshes too)"},
                               {"files", files_of(sdk::kNoObject, true)}}},
                    {"objects", objects}};
  core::WriteStreamAtomically(path, [&](std::ostream& out) { out << doc.dump(2) << "\n"; }, false);
}

}  // namespace ccgs::exporters
