// Shared by the exporter tests: a temporary folder and a labelled test scene with known contents.
#pragma once

#include <unistd.h>

#include <filesystem>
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
