#include "exporters/mesh/mesh_gltf.h"

#include "exporters/gltf/gltf_document.h"
#include "framework/core/check.h"

namespace ccgs::exporters {
using nlohmann::json;

void WriteMeshGltf(const std::filesystem::path& path, const scene::SceneGraph& scene,
                   const std::vector<ObjectMesh>& meshes, const ExportFrame& frame, bool binary) {
  CCGS_CHECK(!meshes.empty(), path.string() << ": no meshes to write");
  gltf::BinaryLayout layout;
  json nodes = json::array(), gltf_meshes = json::array(), roots = json::array();
  for (const ObjectMesh& om : meshes) {
    const TriangleMesh& m = *om.mesh;
    const std::size_t v = m.vertices.size() / 3;
    CCGS_CHECK(v > 0 && !m.triangles.empty(), path.string() << ": the mesh of " << om.node->name << " is empty");
    CCGS_CHECK_INPUT(om.node->id < (1 << 24), path.string() << ": object id " << om.node->id
                                                            << " is not exact as a float feature id (>= 2^24)");
    std::vector<float> positions(v * 3), normals, colors, ids(v, static_cast<float>(om.node->id));
    scene::Bounds box;
    for (std::size_t k = 0; k < v; ++k) {
      frame.Position(&m.vertices[k * 3], &positions[k * 3]);
      box.Add(&positions[k * 3]);
    }
    json attributes = json::object();
    attributes["POSITION"] = layout.AddBlobAccessor(gltf::Bytes(positions), v, gltf::kFloat, "VEC3");
    layout.accessor(attributes["POSITION"])["min"] = box.min;
    layout.accessor(attributes["POSITION"])["max"] = box.max;
    if (m.normals.size() == v * 3) {
      normals.resize(v * 3);
      for (std::size_t k = 0; k < v; ++k) frame.Position(&m.normals[k * 3], &normals[k * 3]);
      attributes["NORMAL"] = layout.AddBlobAccessor(gltf::Bytes(normals), v, gltf::kFloat, "VEC3");
    }
    if (m.colors.size() == v * 3) {
      colors.resize(v * 3);
      for (std::size_t k = 0; k < v * 3; ++k) colors[k] = SrgbToLinear(m.colors[k] / 255.0f);
      attributes["COLOR_0"] = layout.AddBlobAccessor(gltf::Bytes(colors), v, gltf::kFloat, "VEC3");
    }
    attributes[gltf::kFeatureIdAttribute] = layout.AddBlobAccessor(gltf::Bytes(ids), v, gltf::kFloat, "SCALAR");
    const std::size_t indices = layout.AddBlobAccessor(gltf::Bytes(m.triangles), m.triangles.size(), gltf::kUnsignedInt,
                                                       "SCALAR", gltf::kElementArrayBuffer);
    json primitive = {{"attributes", attributes},
                      {"indices", indices},
                      {"mode", 4},
                      {"material", 0},
                      {"extensions", {{gltf::kMeshFeatures, gltf::MeshFeatures(1)}}}};
    gltf_meshes.push_back({{"name", om.node->name}, {"primitives", json::array({primitive})}});
    nodes.push_back({{"name", om.node->name},
                     {"mesh", gltf_meshes.size() - 1},
                     {"extras",
                      {{"id", om.node->id},
                       {"class", om.node->class_name.empty() ? json(nullptr) : json(om.node->class_name)},
                       {"gaussians", om.node->count()}}}});
    roots.push_back(nodes.size() - 1);
  }
  json doc = {{"scene", 0},
              {"scenes", json::array({{{"name", scene.name()}, {"nodes", roots}, {"extras", {{"axes", frame.Description()}}}}})},
              {"nodes", nodes},
              {"meshes", gltf_meshes},
              // Vertex colours multiply the base colour; a dielectric, fully rough surface shows
              // them as they are (glTF's default material is metallic).
              {"materials", json::array({{{"name", "vertex colour"},
                                          {"pbrMetallicRoughness", {{"metallicFactor", 0.0}, {"roughnessFactor", 1.0}}}}})}};
  gltf::AddObjectTable(doc, layout, scene);
  gltf::WriteGltf(path, std::move(doc), layout, binary);
}

}  // namespace ccgs::exporters
