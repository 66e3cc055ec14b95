// Shared by the exporter tests: a temporary folder and a labelled test scene with known contents.
#pragma once

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "framework/scene/field_from_point_cloud.h"
#include "framework/scene/scene_graph.h"

namespace ccgs::exporters::testing {

inline std::filesystem::path FreshDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("ccgs_export_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// 3 objects (ids 1..3) plus unlabelled Gaussians, SH degree 3, class names for ids 1 and 3.
inline scene::SceneGraph TestScene(std::size_t n = 3000) {
  scene::RandomFieldOptions o;
  o.gaussians = n;
  o.objects = 3;
  o.unlabelled_every = 5;
  o.sh_degree = 3;
  return scene::SceneGraph(scene::RandomField(o), {{1, "chair"}, {3, "lamp"}});
}

// Two objects whose Gaussians lie flat on spheres (normals along their shortest axis), SH degree 0,
// diffuse colour dc (1, 0, -1): what surface meshing can be checked against.
struct Sphere {
  float centre[3];
  float radius;
};
inline constexpr Sphere kSpheres[2] = {{{0, 0, 3}, 0.5f}, {{2, 0, 3}, 0.3f}};

inline scene::SceneGraph SphereScene(std::size_t per_sphere) {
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

}  // namespace ccgs::exporters::testing

#include <array>
#include <cstdio>
#include <sys/wait.h>

namespace ccgs::exporters::testing {

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

// Runs a shell command, capturing its output.
inline CommandResult RunCommand(const std::string& command) {
  CommandResult result;
  std::FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer;
  std::size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) result.output.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

}  // namespace ccgs::exporters::testing
