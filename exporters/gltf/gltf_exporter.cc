#include "exporters/gltf/gltf_exporter.h"

#include <nlohmann/json.hpp>
#include <algorithm>
#include <cstring>

#include "exporters/common/frame.h"
#include "exporters/gltf/gltf_document.h"
#include "framework/core/check.h"

namespace ccgs::exporters {
namespace {
using nlohmann::json;
using gltf::kFloat;

constexpr const char* kExtension = "KHR_gaussian_splatting";

enum class Kind { kPosition, kColor, kRotation, kScale, kOpacity, kSh, kLabel };

struct Attribute {
  std::string semantic;
  Kind kind;
  const char* type;  // "VEC3" …
  int component_type;
  int components;
  int bytes;  // per Gaussian
  int l = 0, c = 0;
};

std::vector<Attribute> Attributes(int sh_degree) {
  std::vector<Attribute> a = {
      {"POSITION", Kind::kPosition, "VEC3", kFloat, 3, 12},
      {"COLOR_0", Kind::kColor, "VEC4", kFloat, 4, 16},
      {"KHR_gaussian_splatting:ROTATION", Kind::kRotation, "VEC4", kFloat, 4, 16},
      {"KHR_gaussian_splatting:SCALE", Kind::kScale, "VEC3", kFloat, 3, 12},
      {"KHR_gaussian_splatting:OPACITY", Kind::kOpacity, "SCALAR", kFloat, 1, 4},
  };
  for (int l = 0; l <= sh_degree; ++l) {
    for (int c = 0; c <= 2 * l; ++c) {
      a.push_back({"KHR_gaussian_splatting:SH_DEGREE_" + std::to_string(l) + "_COEF_" + std::to_string(c), Kind::kSh,
                   "VEC3", kFloat, 3, 12, l, c});
    }
  }
  a.push_back({gltf::kFeatureIdAttribute, Kind::kLabel, "SCALAR", kFloat, 1, 4});
  return a;
}

// Fills `out` with attribute `a` of the Gaussians idx[0..n).
// `sh` holds the chunk's SH blocks already in the export frame ([n * K * 3]).
void Fill(const Attribute& a, const sdk::GaussianField& f, const ExportFrame& frame, const std::uint32_t* idx,
          std::size_t n, const float* sh, char* out) {
  const std::size_t sh_per = static_cast<std::size_t>(f.sh_coefficients()) * 3;
  float* fo = reinterpret_cast<float*>(out);
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t i = idx[j];
    switch (a.kind) {
      case Kind::kPosition: frame.Position(&f.means[i * 3], fo + j * 3); break;
      case Kind::kColor:  // linear, as glTF defines COLOR_0 (exporter.h: colour transfer)
        for (int c = 0; c < 3; ++c) fo[j * 4 + c] = SrgbToLinear(DcToSrgb(f.sh[i * sh_per + c]));
        fo[j * 4 + 3] = Sigmoid(f.opacity_logits[i]);
        break;
      case Kind::kRotation: frame.Rotation(&f.rotations[i * 4], fo + j * 4); break;
      case Kind::kScale:
        for (int k = 0; k < 3; ++k) fo[j * 3 + k] = std::exp(f.log_scales[i * 3 + k]);
        break;
      case Kind::kOpacity: fo[j] = Sigmoid(f.opacity_logits[i]); break;
      case Kind::kSh: std::memcpy(fo + j * 3, sh + j * sh_per + (a.l * a.l + a.c) * 3, 12); break;
      case Kind::kLabel: fo[j] = static_cast<float>(f.labels[i]); break;
    }
  }
}

json BoxJson(const scene::Bounds& b) { return {{"min", b.min}, {"max", b.max}}; }

class GltfExporter : public Exporter {
 public:
  explicit GltfExporter(bool binary) : binary_(binary) {}
  std::string name() const override { return binary_ ? "glb" : "gltf"; }
  std::string description() const override {
    return binary_ ? "glTF binary with KHR_gaussian_splatting, one node per object"
                   : "glTF JSON + .bin with KHR_gaussian_splatting, one node per object";
  }
  std::vector<std::string> extensions() const override { return {binary_ ? "glb" : "gltf"}; }

  std::vector<ExportedFile> Export(const scene::SceneGraph& scene, const ExportOptions& options) const override {
    const std::string ext = binary_ ? ".glb" : ".gltf";
    std::vector<ExportedFile> files;
    const auto path = options.out_dir / (options.scene_name + ext);
    WriteSplatGltf(path, scene, SceneNodes(scene, options), options, binary_);
    files.push_back({name(), path, sdk::kNoObject, true});
    if (options.per_object) {
      const auto objects = ForEachObject(scene, [&](const scene::ObjectNode& node) {
        const auto object_path = options.out_dir / (ObjectStem(node.id) + ext);
        WriteSplatGltf(object_path, scene, {&node}, options, binary_);
        return ExportedFile{name(), object_path, node.id, false};
      });
      files.insert(files.end(), objects.begin(), objects.end());
    }
    return files;
  }

 private:
  bool binary_;
};

}  // namespace

void WriteSplatGltf(const std::filesystem::path& path, const scene::SceneGraph& scene,
                    const std::vector<const scene::ObjectNode*>& nodes, const ExportOptions& options, bool binary) {
  const sdk::GaussianField& field = scene.field();
  CCGS_CHECK_INPUT(!nodes.empty(), path.string() << ": nothing to export (the scene has no Gaussians)");
  const ExportFrame frame = ExportFrame::YUp(scene, options.gltf_y_up);
  const std::vector<Attribute> attributes = Attributes(field.sh_degree);

  gltf::BinaryLayout layout;
  json meshes = json::array(), gltf_nodes = json::array();
  json root = {{"name", scene.name()}, {"children", json::array()}};
  root["extras"] = {{"generator", "ccgs"}, {"objects", scene.objects().size()}, {"axes", frame.Description()}};
  gltf_nodes.push_back(root);
  std::vector<std::vector<std::size_t>> node_views;  // per node, the view of each attribute
  for (const scene::ObjectNode* node : nodes) {
    CCGS_CHECK_INPUT(node->count() > 0, path.string() << ": node '" << node->name << "' has no Gaussians");
    CCGS_CHECK_INPUT(node->count() < (std::size_t{1} << 31), path.string() << ": node '" << node->name
                                                                         << "' is too large for glTF");
    CCGS_CHECK_INPUT(node->id < (1 << 24), path.string() << ": object id " << node->id
                                                         << " is not exact as a float feature id (>= 2^24)");
    // POSITION min/max over the exported values, exactly.
    scene::Bounds box;
    for (const std::uint32_t i : node->gaussians) {
      float p[3];
      frame.Position(&field.means[i * 3], p);
      box.Add(p);
    }
    json prim_attributes = json::object();
    node_views.emplace_back();
    for (const Attribute& a : attributes) {
      const std::size_t accessor = layout.AddAccessor(node->count(), a.component_type, a.type);
      node_views.back().push_back(layout.accessors()[accessor]["bufferView"].get<std::size_t>());
      if (a.kind == Kind::kPosition) {
        layout.accessor(accessor)["min"] = box.min;
        layout.accessor(accessor)["max"] = box.max;
      }
      prim_attributes[a.semantic] = accessor;
    }
    json primitive = {{"attributes", prim_attributes},
                      {"mode", 0},
                      {"extensions",
                       {{kExtension,
                         {{"kernel", "ellipse"},
                          {"colorSpace", "srgb_rec709_display"},
                          {"projection", "perspective"},
                          {"sortingMethod", "cameraDistance"}}},
                        {gltf::kMeshFeatures, gltf::MeshFeatures(node->id == sdk::kNoObject ? 0 : 1)}}}};
    meshes.push_back({{"name", node->name}, {"primitives", json::array({primitive})}});
    json extras = {{"id", node->id},
                   {"class", node->class_name.empty() ? json(nullptr) : json(node->class_name)},
                   {"color", node->color},
                   {"bbox", BoxJson(frame.Box(node->body))},
                   {"bbox_all", BoxJson(frame.Box(node->bounds))},
                   {"gaussians", node->count()}};
    gltf_nodes.push_back({{"name", node->name}, {"mesh", meshes.size() - 1}, {"extras", extras}});
    gltf_nodes[0]["children"].push_back(gltf_nodes.size() - 1);
  }
  json doc = {{"extensionsUsed", {kExtension}},
              {"scene", 0},
              {"scenes", {{{"name", scene.name()}, {"nodes", {0}}}}},
              {"nodes", gltf_nodes},
              {"meshes", meshes}};
  gltf::AddObjectTable(doc, layout, scene);

  // Streams the splat data in chunks of Gaussians: each chunk's values of every attribute are
  // computed together (one visit of each Gaussian's data) and written at their place in the
  // attribute's view, so memory stays small whatever the field's size.
  auto write_streamed = [&](std::ostream& out, std::streamoff start) {
    constexpr std::size_t kChunk = 1 << 15;
    std::vector<char> chunk(kChunk * 16);
    const std::size_t sh_per = static_cast<std::size_t>(field.sh_coefficients()) * 3;
    std::vector<float> sh(kChunk * sh_per);
    for (std::size_t n_index = 0; n_index < nodes.size(); ++n_index) {
      const scene::ObjectNode* node = nodes[n_index];
      for (std::size_t begin = 0; begin < node->count(); begin += kChunk) {
        const std::size_t n = std::min(kChunk, node->count() - begin);
        const std::uint32_t* idx = node->gaussians.data() + begin;
        for (std::size_t j = 0; j < n; ++j) frame.Sh(&field.sh[idx[j] * sh_per], field.sh_coefficients(), &sh[j * sh_per]);
        for (std::size_t a = 0; a < attributes.size(); ++a) {
          Fill(attributes[a], field, frame, idx, n, sh.data(), chunk.data());
          out.seekp(start + static_cast<std::streamoff>(layout.offset(node_views[n_index][a]) + begin * attributes[a].bytes));
          out.write(chunk.data(), static_cast<std::streamsize>(n * attributes[a].bytes));
        }
      }
    }
  };
  gltf::WriteGltf(path, std::move(doc), layout, binary, write_streamed);
}

std::unique_ptr<Exporter> MakeGlbExporter() { return std::make_unique<GltfExporter>(true); }
std::unique_ptr<Exporter> MakeGltfExporter() { return std::make_unique<GltfExporter>(false); }

}  // namespace ccgs::exporters
