// `ccgs edit FIELD [--clean --merge A,B --split ID --rename ID:NAME] --remove ID --move ID:dx,dy,dz
// --rotate ID:ax,ay,az,deg --extract ID --out FIELD2`: the scene-graph edits on a field file. Edits
// apply in the order clean, merge, split, rename (object_edits.h), remove, move, rotate, extract.
// With --render DIR, before.png and after.png show the field from one automatic viewpoint.
#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "framework/cli/arguments.h"
#include "framework/cli/command.h"
#include "framework/cli/object_edits.h"
#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/output_paths.h"
#include "framework/core/timer.h"
#include "framework/io/image_io.h"
#include "framework/render/rasterizer.h"
#include "framework/scene/field_ply.h"
#include "framework/scene/scene_graph.h"

namespace ccgs::cli {
namespace {

// "ID:v1,v2,…" with exactly `values` numbers.
std::pair<sdk::label_t, std::vector<double>> ParseSpec(const std::string& spec, std::size_t values, const char* option) {
  const auto colon = spec.find(':');
  std::vector<double> numbers;
  long id = -1;
  try {
    CCGS_CHECK_INPUT(colon != std::string::npos, "");
    std::size_t id_used = 0;
    id = std::stol(spec.substr(0, colon), &id_used);
    CCGS_CHECK_INPUT(id_used == colon, "");  // "1abc" is not object 1
    std::stringstream in(spec.substr(colon + 1));
    std::string part;
    while (std::getline(in, part, ',')) {
      std::size_t used = 0;
      numbers.push_back(std::stod(part, &used));
      CCGS_CHECK_INPUT(used == part.size(), "");
    }
  } catch (const std::exception&) {
    numbers.clear();
  }
  // Finite as the float a field stores: 1e39 would become infinity.
  const bool finite = std::all_of(numbers.begin(), numbers.end(),
                                  [](double v) { return std::isfinite(v) && std::abs(v) <= 1e30; });
  if (!(id > 0 && id <= std::numeric_limits<sdk::label_t>::max() && numbers.size() == values && finite)) {
    throw UsageError(std::string(option) + " '" + spec + "': expected ID:" +
                     (values == 3 ? "dx,dy,dz" : "ax,ay,az,degrees") +
                     " with a positive ID and finite numbers (at most 1e30 in size)");
  }
  return {static_cast<sdk::label_t>(id), numbers};
}

// The field seen from in front of its bounding box (looking along +z, OpenCV axes).
render::RenderCamera OverviewCamera(const sdk::GaussianField& field, int width, int height) {
  scene::Bounds box;
  for (std::size_t i = 0; i < field.size(); ++i) box.Add(&field.means[i * 3]);
  const auto c = box.Center();
  float radius = 0;
  for (int a = 0; a < 3; ++a) radius = std::max(radius, 0.5f * (box.max[a] - box.min[a]));
  render::RenderCamera camera;
  camera.width = width;
  camera.height = height;
  camera.fx = camera.fy = 0.5f * width / std::tan(0.5f * 1.0472f);  // 60 degrees horizontally
  camera.cx = 0.5f * (width - 1);
  camera.cy = 0.5f * (height - 1);
  const float distance = 1.2f * radius / std::tan(0.5f * 1.0472f) + radius;
  camera.position = {c[0], c[1], c[2] - distance};
  camera.world_to_camera = {1, 0, 0, -camera.position[0], 0, 1, 0, -camera.position[1], 0, 0, 1, -camera.position[2]};
  return camera;
}

void RenderPng(const std::filesystem::path& path, const sdk::GaussianField& field, const render::RenderCamera& camera) {
  sdk::ImageRgb8 image(camera.width, camera.height, 3);
  if (field.size() > 0) {
    std::vector<float> color(static_cast<std::size_t>(camera.width) * camera.height * 3);
    render::RenderOutputs outputs;
    outputs.color = color.data();
    render::ForwardState state;
    // The view is built here rather than with render::ViewOf, whose size check expects
    // N * K SH values instead of N * K * 3.
    render::GaussianParams view;
    view.count = static_cast<std::int64_t>(field.size());
    view.means = field.means.data();
    view.log_scales = field.log_scales.data();
    view.quats = field.rotations.data();
    view.opacity_logits = field.opacity_logits.data();
    view.sh = field.sh.data();
    view.sh_coefficients = field.sh_coefficients();
    view.sh_degree = field.sh_degree;
    render::Forward(core::Device{}, camera, view, render::RenderOptions{}, outputs, &state);
    for (std::size_t k = 0; k < color.size(); ++k) {
      image.pixels[k] = static_cast<std::uint8_t>(std::lround(std::clamp(color[k], 0.0f, 1.0f) * 255));
    }
  }
  io::WriteImagePng(path, image);
}

CommandAction Setup(CLI::App& command, const GlobalOptions& global) {
  struct Args {
    std::string field, out, render_dir;
    std::vector<sdk::label_t> remove;
    std::vector<std::string> move, rotate;
    sdk::label_t extract = sdk::kNoObject;
    float point_scale = 0.01f;
    int render_width = 640, render_height = 480;
    bool json = false;
    scene::FieldReadOptions read;
    ObjectEditArgs objects;
  };
  auto args = std::make_shared<Args>();
  command.add_option("FIELD", args->field, "Field file (3DGS PLY with int label), or a labelled point cloud PLY")->required();
  command.add_option("--out,-o", args->out, "Edited field file to write (.ply, with its .field.json sidecar)")->required();
  command.add_option("--remove", args->remove, "Remove an object (repeatable)");
  command.add_option("--move", args->move, "Move an object: ID:dx,dy,dz (repeatable)");
  command.add_option("--rotate", args->rotate, "Rotate an object about its box centre: ID:ax,ay,az,degrees (repeatable)");
  command.add_option("--extract", args->extract, "Keep only this object (applied last)");
  AddObjectEditOptions(command, args->objects);
  command.add_option("--point-scale", args->point_scale, "Gaussian size when FIELD is a point cloud")
      ->capture_default_str()
      ->check(PositiveFinite());
  command.add_option("--render", args->render_dir, "Write before.png and after.png of the field into this folder");
  command.add_option("--render-width", args->render_width, "Width of the renders")
      ->capture_default_str()
      ->check(CLI::Range(16, 8192));
  command.add_option("--render-height", args->render_height, "Height of the renders")
      ->capture_default_str()
      ->check(CLI::Range(16, 8192));
  command.add_flag("--drop-non-finite", args->read.drop_non_finite,
                   "Leave out Gaussians with a NaN or infinite parameter (default: refuse the file)");
  command.add_flag("--json", args->json, "Print what was done as JSON");
  return [&global, args]() {
    const core::Timer timer;
    // Every command-line value is checked before the field is read.
    std::vector<std::pair<sdk::label_t, std::vector<double>>> moves, rotations;
    for (const auto& spec : args->move) moves.push_back(ParseSpec(spec, 3, "--move"));
    for (const auto& spec : args->rotate) rotations.push_back(ParseSpec(spec, 4, "--rotate"));
    args->objects.Check();
    if (args->remove.empty() && moves.empty() && rotations.empty() && args->extract == sdk::kNoObject &&
        !args->objects.any()) {
      throw UsageError("edit: nothing to do (give --clean, --merge, --split, --rename, --remove, --move, --rotate or --extract)");
    }
    // The output never replaces the input (the field, its sidecar) nor a render replaces either.
    scene::CheckFieldOutputApart(args->out, args->field, "output");
    if (!args->render_dir.empty()) {
      for (const char* name : {"before.png", "after.png"}) {
        core::CheckOutputApart(std::filesystem::path(args->render_dir) / name, "render",
                               {{args->field, "the field", false},
                                {scene::FieldSidecarPath(args->field), "the field's sidecar", false},
                                {args->out, "the output", false}});
      }
    }
    scene::FieldMetadata metadata;
    sdk::GaussianField field = scene::ReadFieldOrPointCloudPly(args->field, args->point_scale, &metadata, args->read);
    render::RenderCamera camera;
    if (!args->render_dir.empty()) {
      core::EnsureWritableDirectory(args->render_dir);
      camera = OverviewCamera(field, args->render_width, args->render_height);
      camera.Check();
      RenderPng(std::filesystem::path(args->render_dir) / "before.png", field, camera);
    }
    const std::size_t before = field.size();
    scene::SceneGraph graph(std::move(field), metadata.class_names);
    scene::ApplyMetadata(graph, metadata);
    nlohmann::json done = nlohmann::json::array();
    ApplyObjectEdits(graph, args->objects, done);
    for (const sdk::label_t id : args->remove) {
      const std::size_t count = graph.Object(id).count();
      graph.RemoveObject(id);
      done.push_back({{"edit", "remove"}, {"id", id}, {"gaussians", count}});
    }
    for (const auto& [id, v] : moves) {
      graph.TranslateObject(id, {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])});
      done.push_back({{"edit", "move"}, {"id", id}, {"offset", v}});
    }
    for (const auto& [id, v] : rotations) {
      const double axis_norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      if (!(axis_norm > 0)) throw UsageError("--rotate " + std::to_string(id) + ": the axis is zero");
      const double half = 0.5 * v[3] * M_PI / 180.0, s = std::sin(half) / axis_norm;
      graph.RotateObject(id, {std::cos(half), v[0] * s, v[1] * s, v[2] * s});
      done.push_back({{"edit", "rotate"}, {"id", id}, {"axis", {v[0], v[1], v[2]}}, {"degrees", v[3]}});
    }
    sdk::GaussianField result;
    scene::FieldMetadata out_metadata = scene::MetadataOf(graph);
    if (args->extract != sdk::kNoObject) {
      result = graph.ExtractObject(args->extract);
      done.push_back({{"edit", "extract"}, {"id", args->extract}, {"gaussians", result.size()}});
      const auto it = out_metadata.class_names.find(args->extract);
      std::map<sdk::label_t, std::string> kept;
      if (it != out_metadata.class_names.end()) kept.insert(*it);
      out_metadata.class_names = kept;
      std::map<sdk::label_t, std::string> kept_name;
      if (const auto n = out_metadata.object_names.find(args->extract); n != out_metadata.object_names.end()) kept_name.insert(*n);
      out_metadata.object_names = kept_name;
    } else {
      result = graph.ReleaseField();
    }
    const std::filesystem::path out(args->out);
    if (out.has_parent_path()) core::EnsureWritableDirectory(out.parent_path());
    scene::WriteFieldPly(out, result, {}, &out_metadata);
    if (!args->render_dir.empty()) RenderPng(std::filesystem::path(args->render_dir) / "after.png", result, camera);
    if (args->json) {
      const nlohmann::json doc = {{"field", args->field},
                                  {"out", args->out},
                                  {"gaussians_before", before},
                                  {"gaussians_after", result.size()},
                                  {"edits", done},
                                  {"renders", args->render_dir.empty() ? nlohmann::json(nullptr) : nlohmann::json(args->render_dir)},
                                  {"seconds", timer.Seconds()}};
      std::printf("%s\n", doc.dump(2).c_str());
    } else {
      for (const auto& d : done) std::printf("  %s\n", d.dump().c_str());
      std::printf("%zu -> %zu Gaussians, written to %s\n", before, result.size(), args->out.c_str());
    }
    return 0;
  };
}

}  // namespace

CCGS_REGISTER_COMMAND(edit, "edit", "Clean, merge, split, rename, remove, move, rotate or extract objects of a field", Setup);

}  // namespace ccgs::cli
