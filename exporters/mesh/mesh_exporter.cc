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

#include <Eigen/Eigenvalues>

#include "exporters/mesh/mesh_gltf.h"
#include "framework/algorithms/point_index.h"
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

// Principal axes of points: eigenvalues ascending and their unit eigenvectors (columns of `axes`).
void PrincipalAxes(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& centre, Eigen::Vector3d* values,
                   Eigen::Matrix3d* axes) {
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - centre) * (p - centre).transpose();
  cov /= static_cast<double>(std::max<std::size_t>(points.size(), 1));
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  *values = solver.eigenvalues().cwiseMax(0.0);
  *axes = solver.eigenvectors();
}

// A thin object's surface: its samples projected on their best-fit plane, rasterised into square
// cells of `cell` (the occupied ones, two triangles each, sharing corners), so a rug or a poster
// is a sheet of the object's outline rather than a closed blob. Vertex colours average the
// samples of the cells around each corner; normals are the plane's, facing `facing`.
TriangleMesh PlanePatch(const open3d::geometry::PointCloud& cloud, const Eigen::Vector3d& centre, const Eigen::Matrix3d& axes,
                        double cell, const Eigen::Vector3d& facing) {
  const Eigen::Vector3d u = axes.col(2), v = axes.col(1);
  Eigen::Vector3d n = axes.col(0);
  if (n.dot(facing) < 0) n = -n;
  double u0 = 1e300, v0 = 1e300, u1 = -1e300, v1 = -1e300;
  std::vector<std::pair<double, double>> uv(cloud.points_.size());
  for (std::size_t k = 0; k < uv.size(); ++k) {
    const Eigen::Vector3d d = cloud.points_[k] - centre;
    uv[k] = {d.dot(u), d.dot(v)};
    u0 = std::min(u0, uv[k].first), u1 = std::max(u1, uv[k].first);
    v0 = std::min(v0, uv[k].second), v1 = std::max(v1, uv[k].second);
  }
  const int nu = std::clamp(static_cast<int>(std::ceil((u1 - u0) / cell)), 1, 512);
  const int nv = std::clamp(static_cast<int>(std::ceil((v1 - v0) / cell)), 1, 512);
  const double cu = std::max((u1 - u0) / nu, 1e-9), cv = std::max((v1 - v0) / nv, 1e-9);
  std::vector<int> count(static_cast<std::size_t>(nu) * nv, 0);
  std::vector<Eigen::Vector3d> colour(count.size(), Eigen::Vector3d::Zero());
  for (std::size_t k = 0; k < uv.size(); ++k) {
    const int i = std::clamp(static_cast<int>((uv[k].first - u0) / cu), 0, nu - 1);
    const int j = std::clamp(static_cast<int>((uv[k].second - v0) / cv), 0, nv - 1);
    ++count[static_cast<std::size_t>(j) * nu + i];
    colour[static_cast<std::size_t>(j) * nu + i] += cloud.colors_[k];
  }
  TriangleMesh out;
  std::vector<std::int64_t> corner(static_cast<std::size_t>(nu + 1) * (nv + 1), -1);
  std::vector<Eigen::Vector3d> corner_colour;
  std::vector<int> corner_cells;
  const auto corner_of = [&](int i, int j, const Eigen::Vector3d& c) {
    std::int64_t& id = corner[static_cast<std::size_t>(j) * (nu + 1) + i];
    if (id < 0) {
      id = static_cast<std::int64_t>(out.vertices.size() / 3);
      const Eigen::Vector3d p = centre + (u0 + i * cu) * u + (v0 + j * cv) * v;
      for (int a = 0; a < 3; ++a) out.vertices.push_back(static_cast<float>(p[a])), out.normals.push_back(static_cast<float>(n[a]));
      corner_colour.push_back(Eigen::Vector3d::Zero());
      corner_cells.push_back(0);
    }
    corner_colour[id] += c;
    ++corner_cells[id];
    return static_cast<std::uint32_t>(id);
  };
  // Triangles wound counter-clockwise seen from n.
  const bool flip = u.cross(v).dot(n) < 0;
  for (int j = 0; j < nv; ++j) {
    for (int i = 0; i < nu; ++i) {
      const std::size_t c = static_cast<std::size_t>(j) * nu + i;
      if (count[c] == 0) continue;
      const Eigen::Vector3d mean = colour[c] / count[c];
      const std::uint32_t a = corner_of(i, j, mean), b = corner_of(i + 1, j, mean), d = corner_of(i + 1, j + 1, mean),
                          e = corner_of(i, j + 1, mean);
      if (flip) {
        out.triangles.insert(out.triangles.end(), {a, d, b, a, e, d});
      } else {
        out.triangles.insert(out.triangles.end(), {a, b, d, a, d, e});
      }
    }
  }
  for (std::size_t k = 0; k < corner_colour.size(); ++k) {
    const Eigen::Vector3d c = corner_colour[k] / std::max(corner_cells[k], 1);
    for (int a = 0; a < 3; ++a) out.colors.push_back(static_cast<std::uint8_t>(std::lround(std::clamp(c[a], 0.0, 1.0) * 255)));
  }
  return out;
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
    const ExportFrame frame = ExportFrame::YUp(scene, options.gltf_y_up);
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
  // The samples' spacing sizes the surface's detail (cells of a plane patch, Poisson's depth).
  std::vector<float> xyz;
  xyz.reserve(cloud.points_.size() * 3);
  for (const auto& p : cloud.points_) xyz.insert(xyz.end(), {float(p[0]), float(p[1]), float(p[2])});
  const double spacing = std::max(algorithms::MedianSpacing(xyz), 1e-6);
  Eigen::Vector3d values;
  Eigen::Matrix3d axes;
  PrincipalAxes(cloud.points_, centre, &values, &axes);
  const double thickness = std::sqrt(values[0]), width = std::sqrt(values[1]);
  if (options.flat_ratio > 0 && thickness <= options.flat_ratio * width) {
    // Thin and flat: a plane patch, facing the side most Gaussian normals point to.
    Eigen::Vector3d facing = Eigen::Vector3d::Zero();
    for (const auto& normal : cloud.normals_) facing += normal.dot(axes.col(0)) >= 0 ? axes.col(0) : Eigen::Vector3d(-axes.col(0));
    return PlanePatch(cloud, centre, axes, std::max(2.5 * spacing, std::sqrt(values[2]) / 200), facing);
  }
  for (std::size_t k = 0; k < cloud.points_.size(); ++k) {
    if (cloud.normals_[k].dot(cloud.points_[k] - centre) < 0) cloud.normals_[k] = -cloud.normals_[k];
  }
  std::shared_ptr<open3d::geometry::TriangleMesh> mesh;
  if (options.method == "poisson") {
    std::vector<double> density;
    // Depth for about two octree cells per sample spacing across the object, at most the option's:
    // a small object needs no 256^3 grid (the depth-8 grid of every object was most of an export's time).
    const Eigen::Vector3d extent = cloud.GetMaxBound() - cloud.GetMinBound();
    const int depth = std::clamp(static_cast<int>(std::ceil(std::log2(1.1 * extent.maxCoeff() / (0.5 * spacing)))), 4,
                                 options.poisson_depth);
    std::tie(mesh, density) = open3d::geometry::TriangleMesh::CreateFromPointCloudPoisson(
        cloud, static_cast<std::size_t>(depth), 0.0f, 1.1f, false, 1);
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
  if (mesh && !mesh->triangles_.empty() && options.max_overhang >= 0) {
    // Poisson closes surfaces beyond the samples; what lies farther than max_overhang outside the
    // object's box of samples is not the object.
    const Eigen::Vector3d lo = (cloud.GetMinBound().array() - options.max_overhang).matrix();
    const Eigen::Vector3d hi = (cloud.GetMaxBound().array() + options.max_overhang).matrix();
    std::vector<bool> drop(mesh->vertices_.size());
    for (std::size_t k = 0; k < drop.size(); ++k) {
      const auto& p = mesh->vertices_[k];
      drop[k] = (p.array() < lo.array()).any() || (p.array() > hi.array()).any();
    }
    mesh->RemoveVerticesByMask(drop);
  }
  if (!mesh || mesh->triangles_.empty()) {
    // Too few or too scattered samples for a surface: their convex hull still says where the object is.
    try {
      mesh = std::get<0>(cloud.ComputeConvexHull(true));
      if (mesh && !mesh->triangles_.empty()) {
        // Colour of the nearest sample per hull vertex (every hull vertex is a sample).
        open3d::geometry::KDTreeFlann tree(cloud);
        mesh->vertex_colors_.resize(mesh->vertices_.size());
        for (std::size_t k = 0; k < mesh->vertices_.size(); ++k) {
          std::vector<int> index(1);
          std::vector<double> d2(1);
          tree.SearchKNN(mesh->vertices_[k], 1, index, d2);
          mesh->vertex_colors_[k] = cloud.colors_[index[0]];
        }
      }
    } catch (const std::exception&) {
      mesh.reset();  // degenerate samples (all on a line): no surface
    }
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
  // PLY, OBJ and STL meshes are in the glTF files' frame too (one object lands in one place in
  // every tool), so the vertices and normals turn here.
  TriangleMesh turned_mesh;
  if (!frame.identity()) {
    turned_mesh = mesh;
    for (std::size_t k = 0; k < v; ++k) frame.Position(&mesh.vertices[k * 3], &turned_mesh.vertices[k * 3]);
    if (mesh.normals.size() == v * 3) {
      for (std::size_t k = 0; k < v; ++k) frame.Position(&mesh.normals[k * 3], &turned_mesh.normals[k * 3]);
    }
  }
  const TriangleMesh& out_mesh = frame.identity() ? mesh : turned_mesh;
  if (extension == "ply") {
    // The object id on every vertex, as `label` (Open3D, Blender) and `scalar_label` (the name
    // under which CloudCompare keeps a PLY property as a scalar field).
    io::PlyElement vertex("vertex", v);
    static const char* kNames[2][3] = {{"x", "y", "z"}, {"nx", "ny", "nz"}};
    for (int group = 0; group < 2; ++group) {
      const std::vector<float>& values = group == 0 ? out_mesh.vertices : out_mesh.normals;
      if (values.size() != v * 3) continue;
      for (int a = 0; a < 3; ++a) {
        std::vector<float> column(v);
        for (std::size_t k = 0; k < v; ++k) column[k] = values[k * 3 + a];
        vertex.Add(kNames[group][a], std::move(column));
      }
    }
    if (out_mesh.colors.size() == v * 3) {
      static const char* kColours[3] = {"red", "green", "blue"};
      for (int a = 0; a < 3; ++a) {
        std::vector<std::uint8_t> column(v);
        for (std::size_t k = 0; k < v; ++k) column[k] = out_mesh.colors[k * 3 + a];
        vertex.Add(kColours[a], std::move(column));
      }
    }
    vertex.Add("label", std::vector<std::int32_t>(v, static_cast<std::int32_t>(node.id)));
    vertex.Add("scalar_label", std::vector<std::int32_t>(v, static_cast<std::int32_t>(node.id)));
    io::PlyElement face("face", t);
    std::vector<std::int32_t> indices(out_mesh.triangles.begin(), out_mesh.triangles.end());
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
  for (std::size_t k = 0; k < v; ++k) m->mVertices[k] = {out_mesh.vertices[k * 3], out_mesh.vertices[k * 3 + 1], out_mesh.vertices[k * 3 + 2]};
  if (out_mesh.normals.size() == v * 3) {
    m->mNormals = new aiVector3D[v];
    for (std::size_t k = 0; k < v; ++k) m->mNormals[k] = {out_mesh.normals[k * 3], out_mesh.normals[k * 3 + 1], out_mesh.normals[k * 3 + 2]};
  }
  if (out_mesh.colors.size() == v * 3) {
    m->mColors[0] = new aiColor4D[v];
    for (std::size_t k = 0; k < v; ++k) {
      m->mColors[0][k] = {out_mesh.colors[k * 3] / 255.0f, out_mesh.colors[k * 3 + 1] / 255.0f, out_mesh.colors[k * 3 + 2] / 255.0f, 1.0f};
    }
  }
  m->mNumFaces = static_cast<unsigned int>(t);
  m->mFaces = new aiFace[t];
  for (std::size_t k = 0; k < t; ++k) {
    m->mFaces[k].mNumIndices = 3;
    m->mFaces[k].mIndices = new unsigned int[3]{out_mesh.triangles[k * 3], out_mesh.triangles[k * 3 + 1], out_mesh.triangles[k * 3 + 2]};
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
