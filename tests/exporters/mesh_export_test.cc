// Per-object meshes: Gaussians lying flat on two spheres are meshed (Poisson and ball pivoting),
// written through assimp in several formats and read back by assimp; the surfaces must lie on the
// spheres.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "exporters/mesh/mesh_exporter.h"
#include "exporters/registry/registry.h"
#include "framework/core/check.h"
#include "tests/exporters/export_test_util.h"

namespace ccgs::exporters {
namespace {
namespace fs = std::filesystem;

struct Sphere {
  float centre[3];
  float radius;
};
const Sphere kSpheres[2] = {{{0, 0, 3}, 0.5f}, {{2, 0, 3}, 0.3f}};

scene::SceneGraph SphereScene(std::size_t per_sphere) {
  std::mt19937 rng(7);
  std::normal_distribution<float> normal;
  sdk::GaussianField f;
  f.sh_degree = 0;
  f.identity_dim = 0;
  for (int s = 0; s < 2; ++s) {
    for (std::size_t k = 0; k < per_sphere; ++k) {
      float n[3] = {normal(rng), normal(rng), normal(rng)};
      const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      for (float& v : n) v /= len;
      for (int a = 0; a < 3; ++a) f.means.push_back(kSpheres[s].centre[a] + kSpheres[s].radius * n[a]);
      f.log_scales.insert(f.log_scales.end(), {-3.5f, -3.5f, -7.0f});  // flat: z is the shortest axis
      // Rotation taking z to n: (1 + n_z, -n_y, n_x, 0), normalised by the rasteriser.
      f.rotations.insert(f.rotations.end(), {1 + n[2] + 1e-4f, -n[1], n[0], 0});
      f.opacity_logits.push_back(3.0f);
      f.sh.insert(f.sh.end(), {1.0f, 0.0f, -1.0f});
      f.labels.push_back(s + 1);
    }
  }
  return scene::SceneGraph(std::move(f));
}

// Fraction of the mesh's vertices within `tolerance` (relative) of the sphere's surface.
double OnSphere(const TriangleMesh& mesh, const Sphere& s, double tolerance) {
  std::size_t near = 0;
  const std::size_t v = mesh.vertices.size() / 3;
  for (std::size_t k = 0; k < v; ++k) {
    double d = 0;
    for (int a = 0; a < 3; ++a) d += std::pow(mesh.vertices[k * 3 + a] - s.centre[a], 2);
    near += std::abs(std::sqrt(d) - s.radius) < tolerance * s.radius;
  }
  return v ? static_cast<double>(near) / v : 0.0;
}

TEST(MeshExport, PoissonMeshesLieOnTheObjectsInEveryFormat) {
  const fs::path dir = testing::FreshDir("mesh");
  const scene::SceneGraph scene = SphereScene(1500);
  for (const char* extension : {"obj", "gltf", "fbx", "ply"}) {
    ExportOptions options;
    options.out_dir = dir / extension;
    options.mesh.extension = extension;
    options.mesh.poisson_depth = 6;
    const auto summary = ExportScene(scene, {"mesh"}, options);
    ASSERT_EQ(summary.files.size(), 2u) << extension;
    for (int s = 0; s < 2; ++s) {
      const fs::path path = options.out_dir / ("object_" + std::to_string(s + 1) + "_mesh." + extension);
      ASSERT_TRUE(fs::exists(path)) << path;
      const TriangleMesh mesh = ReadMesh(path);
      EXPECT_GT(mesh.triangles.size() / 3, 200u) << path;
      EXPECT_GT(OnSphere(mesh, kSpheres[s], 0.1), 0.9) << path;
    }
    for (const auto& entry : fs::directory_iterator(options.out_dir)) {
      EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
      EXPECT_TRUE(entry.is_regular_file()) << entry.path() << ": staging folder left behind";
    }
  }
  EXPECT_TRUE(fs::exists(dir / "obj" / "object_1_mesh.mtl"));
  EXPECT_TRUE(fs::exists(dir / "gltf" / "object_1_mesh.bin"));
  if (!HasFailure()) fs::remove_all(dir);
}

TEST(MeshExport, BallPivotingAndTooFewSamples) {
  const scene::SceneGraph scene = SphereScene(1500);
  MeshOptions options;
  options.method = "ball_pivoting";
  const TriangleMesh mesh = ReconstructObjectMesh(scene.field(), scene.Object(2), options);
  EXPECT_GT(mesh.triangles.size() / 3, 500u);
  EXPECT_GT(OnSphere(mesh, kSpheres[1], 0.02), 0.99);
  ASSERT_EQ(mesh.colors.size(), mesh.vertices.size());
  // Diffuse colour of dc (1, 0, -1): 0.5 + 0.2821 * dc -> (199, 128, 56).
  EXPECT_EQ(mesh.colors[0], 199);
  EXPECT_EQ(mesh.colors[1], 128);
  EXPECT_EQ(mesh.colors[2], 56);
  options.min_points = 5000;
  EXPECT_TRUE(ReconstructObjectMesh(scene.field(), scene.Object(2), options).triangles.empty());
  options.method = "marching";
  EXPECT_THROW(options.Check(), InputError);
}

}  // namespace
}  // namespace ccgs::exporters
