#include "exporters/mesh/mesh_exporter.h"

#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <numeric>
#include <open3d/geometry/KDTreeFlann.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/utility/Logging.h>

#include "exporters/mesh/mesh_gltf.h"
#include "framework/core/atomic_file.h"
#include "framework/core/check.h"
#include "framework/core/log.h"
#include "framework/io/ply.h"
#include "framework/scene/sh_rotation.h"

namespace ccgs::exporters {
namespace fs = std::filesystem;

namespace {

// Formats written through assimp. glTF is ccgs's own (mesh_gltf.h); so is PLY (assimp 5.2's binary
// PLY writer declares uchar colours but writes floats). FBX is not offered: assimp 5.2's binary FBX
// writer pads records wrongly (its own reader rejects the files, assimp #4686) and Blender refuses
// its ASCII FBX; GLB opens in Blender, Unity, Unreal, Godot and Maya, with colours and ids.
const char* AssimpFormat(const std::string& extension) {
  if (extension == "obj") return "obj";
  if (extension == "stl") return "stlb";
  return nullptr;
}

std::string Lowercase(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

class MeshExporter : public Exporter {
 public:
  std::string name() const override { return "mesh"; }
  std::string description() const override {
    return "surface mesh per object (Open3D Poisson / ball pivoting): glb, gltf, obj, ply or stl";
  }
  std::vector<std::string> extensions() const override { return {"obj", "gltf", "glb", "ply", "stl"}; }

  std::vector<ExportedFile> Export(const scene::SceneGraph& scene, const ExportOptions& options) const override {
    const std::vector<scene::ObjectNode>& objects = scene.objects();
    std::vector<TriangleMesh> meshes(objects.size());
    // One object at a time: Open3D's Poisson reconstruction is not known to be reentrant.
    for (std::size_t o = 0; o < objects.size(); ++o) meshes[o] = ReconstructObjectMesh(scene.field(), objects[o], options.mesh);
    const ExportFrame frame(options.gltf_y_up, scene.field().sh_degree);
    std::vector<ExportedFile> files;
    std::vector<ObjectMesh> written;
    for (std::size_t o = 0; o < objects.size(); ++o) {
      const scene::ObjectNode& node = objects[o];
      if (meshes[o].triangles.empty()) {
        CCGS_WARN("mesh: object " << node.id << " (" << node.count() << " Gaussians) gave no surface; no mesh written");
        continue;
      }
      const auto path = options.out_dir / (ObjectStem(node.id) + "_mesh." + options.mesh.extension);
      WriteMesh(path, meshes[o], node, scene, frame);
      files.push_back({name(), path, node.id, false});
      written.push_back({&node, &meshes[o]});
    }
    // glTF users also get the whole scene as one file, a node per object.
    const bool gltf = options.mesh.extension == "glb" || options.mesh.extension == "gltf";
    if (gltf && !written.empty()) {
      const auto path = options.out_dir / (options.scene_name + "_mesh." + options.mesh.extension);
      WriteMeshGltf(path, scene, written, frame, options.mesh.extension == "glb");
      files.push_back({name(), path, sdk::kNoObject, true});
    }
    return files;
  }
};

}  // namespace

TriangleMesh ReconstructObjectMesh(const sdk::GaussianField& field, const scene::ObjectNode& node,
                                   const MeshOptions& options) {
  options.Check();
  open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Error);
  open3d::geometry::PointCloud cloud;
  const std::size_t sh_per = static_cast<std::size_t>(field.sh_coefficients()) * 3;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const std::uint32_t i : node.gaussians) {
    if (Sigmoid(field.opacity_logits[i]) < options.min_opacity) continue;
    const Eigen::Vector3d p(field.means[i * 3], field.means[i * 3 + 1], field.means[i * 3 + 2]);
    // The normal of a flat Gaussian is its shortest principal axis: that column of its rotation.
    const float* s = &field.log_scales[i * 3];
    const int axis = static_cast<int>(std::min_element(s, s + 3) - s);
    const float* q = &field.rotations[i * 4];
    const auto r = scene::QuaternionToMatrix({q[0], q[1], q[2], q[3]});
    cloud.points_.push_back(p);
    cloud.normals_.emplace_back(r[axis], r[3 + axis], r[6 + axis]);
    const auto rgb = DcToRgb8(&field.sh[i * sh_per]);
    cloud.colors_.emplace_back(rgb[0] / 255.0, rgb[1] / 255.0, rgb[2] / 255.0);
    centre += p;
  }
  TriangleMesh out;
  if (cloud.points_.size() < static_cast<std::size_t>(options.min_points)) return out;
  centre /= static_cast<double>(cloud.points_.size());
  for (std::size_t k = 0; k < cloud.points_.size(); ++k) {
    if (cloud.normals_[k].dot(cloud.points_[k] - centre) < 0) cloud.normals_[k] = -cloud.normals_[k];
  }
  std::shared_ptr<open3d::geometry::TriangleMesh> mesh;
  if (options.method == "poisson") {
    std::vector<double> density;
    std::tie(mesh, density) = open3d::geometry::TriangleMesh::CreateFromPointCloudPoisson(
        cloud, static_cast<std::size_t>(options.poisson_depth), 0.0f, 1.1f, false, 1);
    if (options.density_quantile > 0 && !density.empty()) {
      std::vector<double> sorted = density;
      const std::size_t q = static_cast<std::size_t>(options.density_quantile * (sorted.size() - 1));
      std::nth_element(sorted.begin(), sorted.begin() + q, sorted.end());
      const double threshold = sorted[q];
      std::vector<bool> drop(density.size());
      for (std::size_t v = 0; v < density.size(); ++v) drop[v] = density[v] < threshold;
      mesh->RemoveVerticesByMask(drop);
    }
  } else {
    const std::vector<double> spacing = cloud.ComputeNearestNeighborDistance();
    const double mean = std::accumulate(spacing.begin(), spacing.end(), 0.0) / std::max<std::size_t>(1, spacing.size());
    mesh = open3d::geometry::TriangleMesh::CreateFromPointCloudBallPivoting(cloud, {1.5 * mean, 3 * mean, 6 * mean});
  }
  if (!mesh || mesh->triangles_.empty()) return out;
  mesh->ComputeVertexNormals();
  const std::size_t v = mesh->vertices_.size();
  out.vertices.resize(v * 3);
  out.normals.resize(v * 3);
  for (std::size_t k = 0; k < v; ++k) {
    for (int a = 0; a < 3; ++a) {
      out.vertices[k * 3 + a] = static_cast<float>(mesh->vertices_[k][a]);
      out.normals[k * 3 + a] = static_cast<float>(mesh->vertex_normals_[k][a]);
    }
  }
  if (mesh->HasVertexColors()) {
    out.colors.resize(v * 3);
    for (std::size_t k = 0; k < v; ++k) {
      for (int a = 0; a < 3; ++a) {
        out.colors[k * 3 + a] = static_cast<std::uint8_t>(std::lround(std::clamp(mesh->vertex_colors_[k][a], 0.0, 1.0) * 255));
      }
    }
  }
  out.triangles.reserve(mesh->triangles_.size() * 3);
  for (const auto& t : mesh->triangles_) {
    for (int a = 0; a < 3; ++a) out.triangles.push_back(static_cast<std::uint32_t>(t[a]));
  }
  return out;
}

void WriteMesh(const fs::path& path, const TriangleMesh& mesh, const scene::ObjectNode& node,
               const scene::SceneGraph& scene, const ExportFrame& frame) {
  const std::string extension = Lowercase(path.extension().string().empty() ? "" : path.extension().string().substr(1));
  MeshOptions format_check;
  format_check.extension = extension;
  format_check.Check();
  const std::size_t v = mesh.vertices.size() / 3, t = mesh.triangles.size() / 3;
  CCGS_CHECK(v > 0 && t > 0, path.string() << ": the mesh is empty");
  const std::string& name = node.name;
  if (extension == "glb" || extension == "gltf") {
    WriteMeshGltf(path, scene, {{&node, &mesh}}, frame, extension == "glb");
    return;
  }
  if (extension == "ply") {
    // The object id on every vertex, as `label` (Open3D, Blender) and `scalar_label` (the name
    // under which CloudCompare keeps a PLY property as a scalar field).
    io::PlyElement vertex("vertex", v);
    static const char* kNames[2][3] = {{"x", "y", "z"}, {"nx", "ny", "nz"}};
    for (int group = 0; group < 2; ++group) {
      const std::vector<float>& values = group == 0 ? mesh.vertices : mesh.normals;
      if (values.size() != v * 3) continue;
      for (int a = 0; a < 3; ++a) {
        std::vector<float> column(v);
        for (std::size_t k = 0; k < v; ++k) column[k] = values[k * 3 + a];
        vertex.Add(kNames[group][a], std::move(column));
      }
    }
    if (mesh.colors.size() == v * 3) {
      static const char* kColours[3] = {"red", "green", "blue"};
      for (int a = 0; a < 3; ++a) {
        std::vector<std::uint8_t> column(v);
        for (std::size_t k = 0; k < v; ++k) column[k] = mesh.colors[k * 3 + a];
        vertex.Add(kColours[a], std::move(column));
      }
    }
    vertex.Add("label", std::vector<std::int32_t>(v, static_cast<std::int32_t>(node.id)));
    vertex.Add("scalar_label", std::vector<std::int32_t>(v, static_cast<std::int32_t>(node.id)));
    io::PlyElement face("face", t);
    std::vector<std::int32_t> indices(mesh.triangles.begin(), mesh.triangles.end());
    face.AddList("vertex_indices", std::move(indices), 3);
    io::PlyData ply;
    ply.comments.push_back("ccgs object mesh: " + name);
    ply.elements.push_back(std::move(vertex));
    ply.elements.push_back(std::move(face));
    io::WritePly(path, ply);
    return;
  }

  const char* format = AssimpFormat(extension);
  CCGS_CHECK(format, path.string() << ": no assimp writer for '." << extension << "'");
  aiScene ai_scene;  // its destructor frees everything hung on it below
  ai_scene.mRootNode = new aiNode(name);
  ai_scene.mRootNode->mNumMeshes = 1;
  ai_scene.mRootNode->mMeshes = new unsigned int[1]{0};
  ai_scene.mNumMaterials = 1;
  ai_scene.mMaterials = new aiMaterial*[1]{new aiMaterial()};
  aiString material_name("object");
  ai_scene.mMaterials[0]->AddProperty(&material_name, AI_MATKEY_NAME);
  ai_scene.mNumMeshes = 1;
  ai_scene.mMeshes = new aiMesh*[1]{new aiMesh()};
  aiMesh* m = ai_scene.mMeshes[0];
  m->mName = aiString(name);
  m->mMaterialIndex = 0;
  m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  m->mNumVertices = static_cast<unsigned int>(v);
  m->mVertices = new aiVector3D[v];
  for (std::size_t k = 0; k < v; ++k) m->mVertices[k] = {mesh.vertices[k * 3], mesh.vertices[k * 3 + 1], mesh.vertices[k * 3 + 2]};
  if (mesh.normals.size() == v * 3) {
    m->mNormals = new aiVector3D[v];
    for (std::size_t k = 0; k < v; ++k) m->mNormals[k] = {mesh.normals[k * 3], mesh.normals[k * 3 + 1], mesh.normals[k * 3 + 2]};
  }
  if (mesh.colors.size() == v * 3) {
    m->mColors[0] = new aiColor4D[v];
    for (std::size_t k = 0; k < v; ++k) {
      m->mColors[0][k] = {mesh.colors[k * 3] / 255.0f, mesh.colors[k * 3 + 1] / 255.0f, mesh.colors[k * 3 + 2] / 255.0f, 1.0f};
    }
  }
  m->mNumFaces = static_cast<unsigned int>(t);
  m->mFaces = new aiFace[t];
  for (std::size_t k = 0; k < t; ++k) {
    m->mFaces[k].mNumIndices = 3;
    m->mFaces[k].mIndices = new unsigned int[3]{mesh.triangles[k * 3], mesh.triangles[k * 3 + 1], mesh.triangles[k * 3 + 2]};
  }

  // Formats with companion files (.mtl, .bin) name them after the main file, so the export goes to
  // a private folder under the final names and each file is renamed into place when all are done.
  const fs::path dir = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  const fs::path staging = core::TemporaryPathFor(dir / (path.stem().string() + "_staging"));
  fs::create_directories(staging);
  try {
    Assimp::Exporter exporter;
    const aiReturn result = exporter.Export(&ai_scene, format, (staging / path.filename()).string());
    CCGS_CHECK(result == aiReturn_SUCCESS, path.string() << ": assimp could not write the mesh: " << exporter.GetErrorString());
    for (const auto& entry : fs::directory_iterator(staging)) fs::rename(entry.path(), dir / entry.path().filename());
  } catch (...) {
    std::error_code ec;
    fs::remove_all(staging, ec);
    throw;
  }
  fs::remove_all(staging);
}

TriangleMesh ReadMesh(const fs::path& path) {
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(path.string(), 0);
  CCGS_CHECK_INPUT(scene && scene->mNumMeshes > 0, path.string() << ": assimp could not read a mesh: " << importer.GetErrorString());
  TriangleMesh out;
  for (unsigned int mi = 0; mi < scene->mNumMeshes; ++mi) {
    const aiMesh* m = scene->mMeshes[mi];
    const auto base = static_cast<std::uint32_t>(out.vertices.size() / 3);
    for (unsigned int k = 0; k < m->mNumVertices; ++k) {
      out.vertices.insert(out.vertices.end(), {m->mVertices[k].x, m->mVertices[k].y, m->mVertices[k].z});
    }
    for (unsigned int f = 0; f < m->mNumFaces; ++f) {
      if (m->mFaces[f].mNumIndices != 3) continue;
      for (int a = 0; a < 3; ++a) out.triangles.push_back(base + m->mFaces[f].mIndices[a]);
    }
  }
  return out;
}

std::unique_ptr<Exporter> MakeMeshExporter() { return std::make_unique<MeshExporter>(); }

}  // namespace ccgs::exporters
