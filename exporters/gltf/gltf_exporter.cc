#include "exporters/gltf/gltf_exporter.h"

#include <nlohmann/json.hpp>
#include <algorithm>
#include <cstring>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/scene/sh_rotation.h"

namespace ccgs::exporters {
namespace {
using nlohmann::json;

constexpr int kFloat = 5126;
constexpr int kUnsignedByte = 5121;
constexpr int kArrayBuffer = 34962;
constexpr const char* kExtension = "KHR_gaussian_splatting";

// The axis change of the export, in one place (see the header).
class AxisFrame {
 public:
  AxisFrame(bool y_up, int sh_degree)
      : y_up_(y_up), sh_(y_up ? std::array<double, 9>{1, 0, 0, 0, -1, 0, 0, 0, -1}
                              : std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1},
                         sh_degree) {}
  bool y_up() const { return y_up_; }
  void Position(const float* p, float* out) const {
    out[0] = p[0];
    out[1] = y_up_ ? -p[1] : p[1];
    out[2] = y_up_ ? -p[2] : p[2];
  }
  // (w, x, y, z) in, unit (x, y, z, w) out.
  void Rotation(const float* q, float* out) const {
    std::array<double, 4> r = {q[0], q[1], q[2], q[3]};
    if (y_up_) r = {-r[1], r[0], -r[3], r[2]};  // (0, 1, 0, 0) * (w, x, y, z)
    double norm = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
    if (!(norm > 0)) r = {1, 0, 0, 0}, norm = 1;
    out[0] = static_cast<float>(r[1] / norm);
    out[1] = static_cast<float>(r[2] / norm);
    out[2] = static_cast<float>(r[3] / norm);
    out[3] = static_cast<float>(r[0] / norm);
  }
  // One Gaussian's SH block [K * 3] in the export's frame.
  void Sh(const float* sh, int k, float* out) const {
    std::memcpy(out, sh, static_cast<std::size_t>(k) * 3 * sizeof(float));
    if (y_up_) sh_.Apply(out);
  }
  scene::Bounds Box(const scene::Bounds& b) const {
    if (!y_up_ || b.empty()) return b;
    scene::Bounds out;
    out.min = {b.min[0], -b.max[1], -b.max[2]};
    out.max = {b.max[0], -b.min[1], -b.min[2]};
    return out;
  }

 private:
  bool y_up_;
  scene::ShRotation sh_;
};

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
      {"COLOR_0", Kind::kColor, "VEC4", kUnsignedByte, 4, 4},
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
  a.push_back({"_LABEL", Kind::kLabel, "SCALAR", kFloat, 1, 4});
  return a;
}

// Fills `out` with attribute `a` of the Gaussians idx[0..n).
// `sh` holds the chunk's SH blocks already in the export frame ([n * K * 3]).
void Fill(const Attribute& a, const sdk::GaussianField& f, const AxisFrame& frame, const std::uint32_t* idx,
          std::size_t n, const float* sh, char* out) {
  const std::size_t sh_per = static_cast<std::size_t>(f.sh_coefficients()) * 3;
  float* fo = reinterpret_cast<float*>(out);
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t i = idx[j];
    switch (a.kind) {
      case Kind::kPosition: frame.Position(&f.means[i * 3], fo + j * 3); break;
      case Kind::kColor: {
        const auto rgb = DcToRgb8(&f.sh[i * sh_per]);
        std::uint8_t* o = reinterpret_cast<std::uint8_t*>(out) + j * 4;
        o[0] = rgb[0];
        o[1] = rgb[1];
        o[2] = rgb[2];
        o[3] = static_cast<std::uint8_t>(std::lround(Sigmoid(f.opacity_logits[i]) * 255.0f));
        break;
      }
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
  const AxisFrame frame(options.gltf_y_up, field.sh_degree);
  const std::vector<Attribute> attributes = Attributes(field.sh_degree);

  json accessors = json::array(), views = json::array(), meshes = json::array(), gltf_nodes = json::array();
  json root = {{"name", scene.name()}, {"children", json::array()}};
  root["extras"] = {{"generator", "ccgs"},
                    {"objects", scene.objects().size()},
                    {"axes", frame.y_up() ? "glTF +Y up: field (x, y, z) exported as (x, -y, -z)"
                                          : "field axes, unchanged"}};
  gltf_nodes.push_back(root);
  std::size_t offset = 0;
  for (const scene::ObjectNode* node : nodes) {
    CCGS_CHECK_INPUT(node->count() > 0, path.string() << ": node '" << node->name << "' has no Gaussians");
    CCGS_CHECK_INPUT(node->count() < (std::size_t{1} << 31), path.string() << ": node '" << node->name
                                                                         << "' is too large for glTF");
    CCGS_CHECK_INPUT(node->id < (1 << 24), path.string() << ": object id " << node->id
                                                         << " is not exact as a float _LABEL (>= 2^24)");
    // POSITION min/max over the exported values, exactly.
    scene::Bounds box;
    for (const std::uint32_t i : node->gaussians) {
      float p[3];
      frame.Position(&field.means[i * 3], p);
      box.Add(p);
    }
    json prim_attributes = json::object();
    for (const Attribute& a : attributes) {
      const std::size_t length = node->count() * a.bytes;
      views.push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}, {"target", kArrayBuffer}});
      json accessor = {{"bufferView", views.size() - 1},
                       {"componentType", a.component_type},
                       {"count", node->count()},
                       {"type", a.type}};
      if (a.kind == Kind::kColor) accessor["normalized"] = true;
      if (a.kind == Kind::kPosition) {
        accessor["min"] = box.min;
        accessor["max"] = box.max;
      }
      accessors.push_back(accessor);
      prim_attributes[a.semantic] = accessors.size() - 1;
      offset += length;  // every length is a multiple of 4: views stay aligned
    }
    json primitive = {{"attributes", prim_attributes},
                      {"mode", 0},
                      {"extensions",
                       {{kExtension,
                         {{"kernel", "ellipse"},
                          {"colorSpace", "srgb_rec709_display"},
                          {"projection", "perspective"},
                          {"sortingMethod", "cameraDistance"}}}}}};
    meshes.push_back({{"name", node->name}, {"primitives", json::array({primitive})}});
    json extras = {{"id", node->id},
                   {"class", node->class_name.empty() ? json(nullptr) : json(node->class_name)},
                   {"color", node->color},
                   {"bbox", BoxJson(frame.Box(node->bounds))},
                   {"gaussians", node->count()}};
    gltf_nodes.push_back({{"name", node->name}, {"mesh", meshes.size() - 1}, {"extras", extras}});
    gltf_nodes[0]["children"].push_back(gltf_nodes.size() - 1);
  }
  const std::size_t bin_length = offset;
  CCGS_CHECK_INPUT(bin_length < 0xFFFFFFF0ull || !binary,
                   path.string() << ": " << bin_length << " bytes of splat data exceed GLB's 4 GiB limit; use --format gltf");
  json buffer = {{"byteLength", bin_length}};
  std::filesystem::path bin_path = path;
  bin_path.replace_extension(".bin");
  if (!binary) buffer["uri"] = bin_path.filename().string();
  const json doc = {{"asset", {{"version", "2.0"}, {"generator", "ccgs"}}},
                    {"extensionsUsed", {kExtension}},
                    {"scene", 0},
                    {"scenes", {{{"name", scene.name()}, {"nodes", {0}}}}},
                    {"nodes", gltf_nodes},
                    {"meshes", meshes},
                    {"accessors", accessors},
                    {"bufferViews", views},
                    {"buffers", {buffer}}};

  // Streams the binary data in chunks of Gaussians: each chunk's values of every attribute are
  // computed together (one visit of each Gaussian's data) and written at their place in the
  // attribute's region.
  auto write_bin = [&](std::ostream& out) {
    const std::streamoff bin_start = out.tellp();
    constexpr std::size_t kChunk = 1 << 15;
    std::vector<char> chunk(kChunk * 16);
    const std::size_t sh_per = static_cast<std::size_t>(field.sh_coefficients()) * 3;
    std::vector<float> sh(kChunk * sh_per);
    std::size_t region = 0;  // offset of the node's first region in the buffer
    for (const scene::ObjectNode* node : nodes) {
      for (std::size_t begin = 0; begin < node->count(); begin += kChunk) {
        const std::size_t n = std::min(kChunk, node->count() - begin);
        std::size_t offset = region;
        const std::uint32_t* idx = node->gaussians.data() + begin;
        for (std::size_t j = 0; j < n; ++j) frame.Sh(&field.sh[idx[j] * sh_per], field.sh_coefficients(), &sh[j * sh_per]);
        for (const Attribute& a : attributes) {
          Fill(a, field, frame, idx, n, sh.data(), chunk.data());
          out.seekp(bin_start + static_cast<std::streamoff>(offset + begin * a.bytes));
          out.write(chunk.data(), static_cast<std::streamsize>(n * a.bytes));
          offset += node->count() * a.bytes;
        }
      }
      for (const Attribute& a : attributes) region += node->count() * a.bytes;
    }
    out.seekp(bin_start + static_cast<std::streamoff>(region));
  };
  std::string text = doc.dump();
  if (!binary) {
    core::WriteStreamAtomically(bin_path, write_bin);
    core::WriteStreamAtomically(path, [&](std::ostream& out) { out << text; }, false);
    return;
  }
  while (text.size() % 4) text.push_back(' ');
  auto put32 = [](std::ostream& out, std::uint32_t v) { out.write(reinterpret_cast<const char*>(&v), 4); };
  core::WriteStreamAtomically(path, [&](std::ostream& out) {
    const std::size_t total = 12 + 8 + text.size() + 8 + bin_length;
    put32(out, 0x46546C67u);  // "glTF"
    put32(out, 2);
    put32(out, static_cast<std::uint32_t>(total));
    put32(out, static_cast<std::uint32_t>(text.size()));
    put32(out, 0x4E4F534Au);  // "JSON"
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    put32(out, static_cast<std::uint32_t>(bin_length));
    put32(out, 0x004E4942u);  // "BIN\0"
    write_bin(out);
  });
}

std::unique_ptr<Exporter> MakeGlbExporter() { return std::make_unique<GltfExporter>(true); }
std::unique_ptr<Exporter> MakeGltfExporter() { return std::make_unique<GltfExporter>(false); }

}  // namespace ccgs::exporters
