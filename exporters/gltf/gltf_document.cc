#include "exporters/gltf/gltf_document.h"

#include <algorithm>
#include <cstdint>

#include "framework/core/atomic_file.h"
#include "framework/core/check.h"

namespace ccgs::exporters::gltf {
using nlohmann::json;

std::size_t BinaryLayout::AddView(std::size_t length, int target) {
  end_ = (end_ + 7) / 8 * 8;
  json view = {{"buffer", 0}, {"byteOffset", end_}, {"byteLength", length}};
  if (target) view["target"] = target;
  views_.push_back(view);
  end_ += length;
  return views_.size() - 1;
}

std::size_t BinaryLayout::AddBlob(std::string bytes, int target) {
  const std::size_t view = AddView(bytes.size(), target);
  blobs_.emplace_back(view, std::move(bytes));
  return view;
}

namespace {
int ComponentBytes(int component_type) { return component_type == 5121 || component_type == 5120 ? 1 : component_type == 5123 || component_type == 5122 ? 2 : 4; }
int Components(const std::string& type) {
  return type == "SCALAR" ? 1 : type == "VEC2" ? 2 : type == "VEC3" ? 3 : type == "VEC4" ? 4 : type == "MAT4" ? 16 : 0;
}
}  // namespace

std::size_t BinaryLayout::AddAccessor(std::size_t count, int component_type, const char* type, int target) {
  const std::size_t view = AddView(count * ComponentBytes(component_type) * Components(type), target);
  accessors_.push_back({{"bufferView", view}, {"componentType", component_type}, {"count", count}, {"type", type}});
  return accessors_.size() - 1;
}

std::size_t BinaryLayout::AddBlobAccessor(std::string bytes, std::size_t count, int component_type, const char* type,
                                          int target) {
  CCGS_CHECK(bytes.size() == count * ComponentBytes(component_type) * Components(type),
             "glTF accessor of " << count << " " << type << " has " << bytes.size() << " bytes");
  const std::size_t view = AddBlob(std::move(bytes), target);
  accessors_.push_back({{"bufferView", view}, {"componentType", component_type}, {"count", count}, {"type", type}});
  return accessors_.size() - 1;
}

void BinaryLayout::WriteBlobs(std::ostream& out, std::streamoff start) const {
  for (const auto& [view, bytes] : blobs_) {
    out.seekp(start + static_cast<std::streamoff>(offset(view)));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
}

void WriteGltf(const std::filesystem::path& path, json doc, const BinaryLayout& layout, bool binary,
               const std::function<void(std::ostream&, std::streamoff)>& write_streamed) {
  // GLB chunks are padded to 4 bytes; the buffer's declared length may stop short of the padding.
  const std::size_t bin_length = (layout.length() + 3) / 4 * 4;
  CCGS_CHECK_INPUT(!binary || bin_length < 0xFFFFFFF0ull,
                   path.string() << ": " << bin_length << " bytes of data exceed GLB's 4 GiB limit; use --format gltf");
  doc["asset"] = {{"version", "2.0"}, {"generator", "ccgs"}};
  doc["bufferViews"] = layout.views();
  doc["accessors"] = layout.accessors();
  json buffer = {{"byteLength", bin_length}};
  std::filesystem::path bin_path = path;
  bin_path.replace_extension(".bin");
  if (!binary) buffer["uri"] = bin_path.filename().string();
  doc["buffers"] = json::array({buffer});

  auto write_bin = [&](std::ostream& out) {
    const std::streamoff start = out.tellp();
    if (write_streamed) write_streamed(out, start);
    layout.WriteBlobs(out, start);
    // Zero padding up to bin_length (also fills the alignment gaps no view covers).
    out.seekp(start + static_cast<std::streamoff>(layout.length()));
    static const char kZeros[8] = {};
    out.write(kZeros, static_cast<std::streamsize>(bin_length - layout.length()));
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
    put32(out, 0x46546C67u);  // "glTF"
    put32(out, 2);
    put32(out, static_cast<std::uint32_t>(12 + 8 + text.size() + 8 + bin_length));
    put32(out, static_cast<std::uint32_t>(text.size()));
    put32(out, 0x4E4F534Au);  // "JSON"
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    put32(out, static_cast<std::uint32_t>(bin_length));
    put32(out, 0x004E4942u);  // "BIN\0"
    write_bin(out);
  });
}

json MeshFeatures(std::size_t objects) {
  return {{"featureIds",
           json::array({{{"featureCount", std::max<std::size_t>(objects, 1)},
                         {"attribute", 0},
                         {"propertyTable", 0},
                         {"nullFeatureId", 0},
                         {"label", "object"}}})}};
}

void AddObjectTable(json& doc, BinaryLayout& layout, const scene::SceneGraph& scene) {
  sdk::label_t max_id = 0;
  for (const auto& node : scene.objects()) max_id = std::max(max_id, node.id);
  const std::size_t rows = static_cast<std::size_t>(max_id) + 1;
  std::vector<std::string> names(rows), classes(rows);
  names[0] = "unlabelled";
  for (const auto& node : scene.objects()) {
    names[node.id] = node.name;
    classes[node.id] = node.class_name;
  }
  auto string_property = [&](const std::vector<std::string>& values) {
    std::string bytes;
    std::vector<std::uint32_t> offsets = {0};
    for (const std::string& v : values) {
      bytes += v;
      offsets.push_back(static_cast<std::uint32_t>(bytes.size()));
    }
    return json{{"values", layout.AddBlob(std::move(bytes))}, {"stringOffsets", layout.AddBlob(Bytes(offsets))}};
  };
  // glTF allows no empty buffer views: a property no object has is left out (none is required).
  json properties = {{"name", string_property(names)}};
  if (std::any_of(classes.begin(), classes.end(), [](const std::string& c) { return !c.empty(); })) {
    properties["class"] = string_property(classes);
  }
  doc["extensions"][kStructuralMetadata] = {
      {"schema",
       {{"id", "ccgs_objects"},
        {"classes",
         {{"object",
           {{"name", "Object"},
            {"description", "A segmented object; its row is its id (0 = unlabelled)"},
            {"properties",
             {{"name", {{"type", "STRING"}, {"description", "scene-graph name, e.g. chair_3"}}},
              {"class", {{"type", "STRING"}, {"description", "class name, empty when unknown"}}}}}}}}}}},
      {"propertyTables",
       json::array({{{"name", "objects"},
                     {"class", "object"},
                     {"count", rows},
                     {"properties", properties}}})}};
  for (const char* extension : {kMeshFeatures, kStructuralMetadata}) {
    auto& used = doc["extensionsUsed"];
    if (std::find(used.begin(), used.end(), extension) == used.end()) used.push_back(extension);
  }
}

}  // namespace ccgs::exporters::gltf
