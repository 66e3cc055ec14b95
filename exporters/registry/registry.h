// Exporters by name and extension, and the one call that exports a scene: the chosen formats plus
// objects.json, the index of every object with its id, class, colour, bounding box, Gaussian count
// and the files written for it (so a user can tell which id is which object without reading pixels).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "exporters/common/exporter.h"

namespace ccgs::exporters {

class ExporterRegistry {
 public:
  // Throws when the name (or one of its extensions) is taken.
  void Register(std::unique_ptr<Exporter> exporter);
  const Exporter* Find(const std::string& name) const;
  // By name, else by extension ("glb", ".pcd"); throws ccgs::InputError listing the names.
  const Exporter& Get(const std::string& name_or_extension) const;
  std::vector<const Exporter*> exporters() const;

 private:
  std::vector<std::unique_ptr<Exporter>> exporters_;
};

// ply (3DGS splats), glb, gltf, cloud (labelled PLY points), pcd, mesh.
const ExporterRegistry& BuiltinExporters();

struct ExportSummary {
  std::vector<ExportedFile> files;
  std::filesystem::path objects_json;
  std::vector<std::pair<std::string, double>> seconds;  // per format, in the order run
};

// Checks options, creates/validates the folder, runs each format (names or extensions; "all" means
// every format but mesh), then writes objects.json. Throws ccgs::InputError for an empty scene,
// an unknown format or an unwritable folder.
ExportSummary ExportScene(const scene::SceneGraph& scene, const std::vector<std::string>& formats,
                          const ExportOptions& options, const ExporterRegistry& registry = BuiltinExporters());

// objects.json for `files` (paths stored relative to its folder).
void WriteObjectsJson(const std::filesystem::path& path, const scene::SceneGraph& scene,
                      const std::vector<ExportedFile>& files);

}  // namespace ccgs::exporters
