#include "exporters/common/exporter.h"

#include <algorithm>
#include <cmath>

#include "framework/core/check.h"
#include "framework/core/parallel_for.h"

namespace ccgs::exporters {

void MeshOptions::Check() const {
  CCGS_CHECK_INPUT(method == "poisson" || method == "ball_pivoting",
                   "mesh method '" << method << "' is unknown; use poisson or ball_pivoting");
  CCGS_CHECK_INPUT(extension != "fbx",
                   "mesh format 'fbx' is not written (no FBX writer that Blender reads is available); use glb, "
                   "which Blender, Unity, Unreal, Godot and Maya import with colours and object ids");
  static const char* kExtensions[] = {"glb", "gltf", "obj", "ply", "stl"};
  CCGS_CHECK_INPUT(std::find(std::begin(kExtensions), std::end(kExtensions), extension) != std::end(kExtensions),
                   "mesh format '" << extension << "' is unknown; use glb, gltf, obj, ply or stl");
  CCGS_CHECK_INPUT(poisson_depth >= 4 && poisson_depth <= 12, "mesh poisson_depth must be 4..12, is " << poisson_depth);
  CCGS_CHECK_INPUT(density_quantile >= 0 && density_quantile < 1,
                   "mesh density_quantile must be in [0, 1), is " << density_quantile);
  CCGS_CHECK_INPUT(min_opacity >= 0 && min_opacity < 1, "mesh min_opacity must be in [0, 1), is " << min_opacity);
  CCGS_CHECK_INPUT(min_points >= 4, "mesh min_points must be >= 4, is " << min_points);
  CCGS_CHECK_INPUT(flat_ratio >= 0 && flat_ratio < 1, "mesh flat_ratio must be in [0, 1), is " << flat_ratio);
  CCGS_CHECK_INPUT(std::isfinite(max_overhang), "mesh max_overhang must be finite, is " << max_overhang);
}

void ExportOptions::Check() const {
  CCGS_CHECK_INPUT(!out_dir.empty(), "export: no output folder given");
  CCGS_CHECK_INPUT(!scene_name.empty() && scene_name.find('/') == std::string::npos,
                   "export: scene name '" << scene_name << "' must be a plain file stem");
  mesh.Check();
}

std::string ObjectStem(sdk::label_t id) { return "object_" + std::to_string(id); }

std::vector<std::uint32_t> SceneIndices(const scene::SceneGraph& scene, const ExportOptions& options) {
  const auto& labels = scene.field().labels;
  std::vector<std::uint32_t> indices;
  indices.reserve(labels.size());
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (options.include_unlabelled || labels[i] != sdk::kNoObject) indices.push_back(static_cast<std::uint32_t>(i));
  }
  return indices;
}

std::vector<const scene::ObjectNode*> SceneNodes(const scene::SceneGraph& scene, const ExportOptions& options) {
  std::vector<const scene::ObjectNode*> nodes;
  for (const auto& node : scene.objects()) nodes.push_back(&node);
  if (options.include_unlabelled && scene.unlabelled().count() > 0) nodes.push_back(&scene.unlabelled());
  return nodes;
}

std::vector<ExportedFile> ForEachObject(const scene::SceneGraph& scene,
                                        const std::function<ExportedFile(const scene::ObjectNode&)>& write) {
  std::vector<ExportedFile> files(scene.objects().size());
  core::ParallelFor(static_cast<std::int64_t>(files.size()), [&](std::int64_t o) { files[o] = write(scene.objects()[o]); });
  return files;
}

std::vector<ExportedFile> ExportGroupedByObject(const scene::SceneGraph& scene, const ExportOptions& options,
                                                const std::string& format, const std::string& extension,
                                                const GaussianWriter& write) {
  std::vector<std::uint32_t> order;
  ExportedFile whole(format, options.out_dir / (options.scene_name + "." + extension), sdk::kNoObject, true);
  for (const scene::ObjectNode* node : SceneNodes(scene, options)) {
    whole.ranges.push_back({node->id, order.size(), node->count()});
    order.insert(order.end(), node->gaussians.begin(), node->gaussians.end());
  }
  write(whole.path, scene.field(), order);
  std::vector<ExportedFile> files = {whole};
  if (options.per_object) {
    const auto objects = ForEachObject(scene, [&](const scene::ObjectNode& node) {
      const auto path = options.out_dir / (ObjectStem(node.id) + "." + extension);
      write(path, scene.field(), node.gaussians);
      return ExportedFile{format, path, node.id, false};
    });
    files.insert(files.end(), objects.begin(), objects.end());
  }
  return files;
}

float DcToSrgb(float dc) { return std::clamp(0.5f + 0.28209479177387814f * dc, 0.0f, 1.0f); }

std::array<std::uint8_t, 3> DcToRgb8(const float* dc) {
  std::array<std::uint8_t, 3> rgb;
  for (int c = 0; c < 3; ++c) rgb[c] = static_cast<std::uint8_t>(std::lround(DcToSrgb(dc[c]) * 255.0f));
  return rgb;
}

float SrgbToLinear(float s) {
  return s <= 0.04045f ? s / 12.92f : std::pow((s + 0.055f) / 1.055f, 2.4f);
}

float LinearToSrgb(float l) {
  return l <= 0.0031308f ? l * 12.92f : 1.055f * std::pow(l, 1.0f / 2.4f) - 0.055f;
}

}  // namespace ccgs::exporters
