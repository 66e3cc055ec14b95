#include "exporters/ply_splat/ply_splat_exporter.h"

#include "framework/scene/field_ply.h"

namespace ccgs::exporters {
namespace {

class PlySplatExporter : public Exporter {
 public:
  std::string name() const override { return "ply"; }
  std::string description() const override { return "3DGS splat PLY (standard layout + int label)"; }
  std::vector<std::string> extensions() const override { return {"ply"}; }

  std::vector<ExportedFile> Export(const scene::SceneGraph& scene, const ExportOptions& options) const override {
    scene::FieldPlyOptions ply;
    ply.identity = false;
    ply.sidecar = false;
    scene::FieldMetadata metadata;  // only the up axis, as a header comment
    metadata.up = scene.up();
    std::vector<ExportedFile> files;
    {
      const auto indices = SceneIndices(scene, options);
      const auto path = options.out_dir / (options.scene_name + ".ply");
      scene::WriteFieldPly(path, scene.field(), ply, &metadata, &indices);
      files.push_back({name(), path, sdk::kNoObject, true});
    }
    if (options.per_object) {
      const auto objects = ForEachObject(scene, [&](const scene::ObjectNode& node) {
        const auto path = options.out_dir / (ObjectStem(node.id) + ".ply");
        scene::WriteFieldPly(path, scene.field(), ply, &metadata, &node.gaussians);
        return ExportedFile{name(), path, node.id, false};
      });
      files.insert(files.end(), objects.begin(), objects.end());
    }
    return files;
  }
};

}  // namespace

std::unique_ptr<Exporter> MakePlySplatExporter() { return std::make_unique<PlySplatExporter>(); }

}  // namespace ccgs::exporters
