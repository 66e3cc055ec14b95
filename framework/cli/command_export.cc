// `ccgs export FIELD --out DIR --format glb,ply,pcd,mesh [--per-object]`: writes the scene graph of
// a field in the chosen formats plus objects.json (exporters/registry).
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "exporters/registry/registry.h"
#include "framework/cli/arguments.h"
#include "framework/cli/command.h"
#include "framework/core/check.h"
#include "framework/core/interrupt.h"
#include "framework/core/log.h"
#include "framework/core/output_paths.h"
#include "framework/core/staged_output.h"
#include "framework/core/timer.h"
#include "framework/scene/field_ply.h"

namespace ccgs::cli {
namespace {

std::vector<std::string> SplitList(const std::vector<std::string>& items) {
  std::vector<std::string> out;
  for (const std::string& item : items) {
    std::stringstream in(item);
    std::string part;
    while (std::getline(in, part, ',')) {
      if (!part.empty()) out.push_back(part);
    }
  }
  return out;
}

CommandAction Setup(CLI::App& command, const GlobalOptions& global) {
  struct Args {
    std::string field;
    std::string out;
    std::vector<std::string> formats = {"glb", "ply"};
    bool per_object = false;
    bool no_unlabelled = false;
    bool no_y_up = false;
    std::string up;
    float point_scale = 0.01f;
    exporters::MeshOptions mesh;
    bool json = false;
    scene::FieldReadOptions read;
  };
  auto args = std::make_shared<Args>();
  std::ostringstream formats;
  for (const auto* e : exporters::BuiltinExporters().exporters()) formats << "\n  " << e->name() << ": " << e->description();
  command.add_option("FIELD", args->field,
                     "Field file (3DGS PLY with int label), or a labelled point cloud PLY (x y z [rgb] label)")
      ->required();
  command.add_option("--out,-o", args->out, "Output folder (created when missing)")->required();
  command.add_option("--format,-f", args->formats,
                     "Comma-separated formats, or 'all' (every format but gltf and mesh):" + formats.str())
      ->delimiter(',');
  command.add_flag("--per-object", args->per_object, "Also write one file per object for each format");
  command.add_flag("--no-unlabelled", args->no_unlabelled, "Leave the unlabelled Gaussians out of the whole-scene files");
  command.add_flag("--no-y-up", args->no_y_up, "glTF: keep the field's axes (default converts to glTF's +Y up; SPZ always is)");
  command.add_option("--up", args->up,
                     "World up axis in the field's coordinates: +x, -x, +y, -y, +z, -z or x,y,z; glTF, SPZ and "
                     "meshes turn it to +Y (default: the field sidecar's, recorded by the run; else -y)");
  command.add_option("--point-scale", args->point_scale, "Gaussian size when FIELD is a point cloud")
      ->capture_default_str()
      ->check(PositiveFinite());
  command.add_option("--mesh-method", args->mesh.method, "mesh: poisson or ball_pivoting")->capture_default_str();
  command.add_option("--mesh-format", args->mesh.extension, "mesh: glb, gltf, obj, ply or stl")->capture_default_str();
  command.add_option("--mesh-depth", args->mesh.poisson_depth, "mesh: Poisson octree depth (4..12)")->capture_default_str();
  command.add_flag("--drop-non-finite", args->read.drop_non_finite,
                   "Leave out Gaussians with a NaN or infinite parameter (default: refuse the file)");
  command.add_flag("--json", args->json, "Print what was written as JSON");
  return [&global, args]() {
    const core::Timer timer;
    const core::InterruptScope interrupts;
    // Formats are checked before the field is read: a typo should not cost a long read.
    for (const std::string& format : SplitList(args->formats)) {
      if (format == "all") continue;
      try {
        exporters::BuiltinExporters().Get(format);
      } catch (const InputError& e) {
        throw UsageError(std::string("--format: ") + e.what());
      }
    }
    std::optional<scene::Vec3d> up;
    if (!args->up.empty()) up = ParseUpOption(args->up);
    core::CheckOutputApart(args->out, "output folder",
                           {{args->field, "the field", false},
                            {scene::FieldSidecarPath(args->field), "the field's sidecar", false}});
    core::StagedOutput staged(args->out, "export");
    scene::FieldMetadata metadata;
    sdk::GaussianField field = scene::ReadFieldOrPointCloudPly(args->field, args->point_scale, &metadata, args->read);
    const double read_seconds = timer.Seconds();
    scene::SceneGraph graph(std::move(field), metadata.class_names);
    scene::ApplyMetadata(graph, metadata);
    if (up) graph.set_up({*up, "option"});
    exporters::ExportOptions options;
    options.out_dir = staged.path();
    options.per_object = args->per_object;
    options.include_unlabelled = !args->no_unlabelled;
    options.gltf_y_up = !args->no_y_up;
    options.mesh = args->mesh;
    auto summary = exporters::ExportScene(graph, SplitList(args->formats), options);
    core::ThrowIfInterrupted(args->out + ": the previous export is unchanged");
    staged.Commit();
    for (auto& f : summary.files) f.path = staged.FinalPathOf(f.path);
    summary.objects_json = staged.FinalPathOf(summary.objects_json);
    if (args->json) {
      nlohmann::json files = nlohmann::json::array();
      for (const auto& f : summary.files) {
        files.push_back({{"format", f.format},
                         {"path", f.path.string()},
                         {"object", f.whole_scene ? nlohmann::json(nullptr) : nlohmann::json(f.object)}});
      }
      nlohmann::json seconds = nlohmann::json::object();
      for (const auto& [name, s] : summary.seconds) seconds[name] = s;
      const nlohmann::json doc = {{"field", args->field},
                                  {"gaussians", graph.field().size()},
                                  {"objects", graph.objects().size()},
                                  {"up", {{"axis", graph.up().Name()}, {"source", graph.up().source}}},
                                  {"files", files},
                                  {"objects_json", summary.objects_json.string()},
                                  {"seconds", {{"read", read_seconds}, {"formats", seconds}, {"total", timer.Seconds()}}}};
      std::printf("%s\n", doc.dump(2).c_str());
    } else {
      std::printf("%zu Gaussians, %zu objects (+%zu unlabelled Gaussians), up %s (%s)\n", graph.field().size(),
                  graph.objects().size(), graph.unlabelled().count(), graph.up().Name().c_str(),
                  graph.up().source.c_str());
      for (const auto& f : summary.files) std::printf("  %-6s %s\n", f.format.c_str(), f.path.string().c_str());
      std::printf("  index  %s\n", summary.objects_json.string().c_str());
      std::printf("%.2f s\n", timer.Seconds());
    }
    return 0;
  };
}

}  // namespace

CCGS_REGISTER_COMMAND(export, "export", "Export a field's objects as GLB / PLY / point clouds / meshes", Setup);

}  // namespace ccgs::cli
