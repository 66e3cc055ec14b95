// glTF 2.0 export of Gaussian splats with KHR_gaussian_splatting: one scene whose node hierarchy is
// the scene graph (a root "scene" node, one child per object and one for the unlabelled
// Gaussians), each with a mesh of one POINTS primitive carrying
//   POSITION (VEC3 float, min/max), COLOR_0 (VEC4 float: diffuse colour, linear as glTF defines
//   COLOR_0, and opacity: the point-cloud fallback), KHR_gaussian_splatting:ROTATION (VEC4 float,
//   unit x y z w), :SCALE (VEC3 float, linear = exp(log-scale)), :OPACITY (SCALAR float, sigmoid
//   of the logit), :SH_DEGREE_0_COEF_0 and :SH_DEGREE_l_COEF_c for l = 1..degree (VEC3 float, RGB,
//   m = -l..l; display-referred, hence colorSpace "srgb_rec709_display"),
//   _FEATURE_ID_0 (SCALAR float, the object id; exact below 2^24) with EXT_mesh_features, and
//   an EXT_structural_metadata property table naming each id (gltf_document.h).
// Node names are the scene graph's ("chair_3", "object_4", "unlabelled"); node extras carry id,
// class, colour, bounding box (in the file's frame) and Gaussian count. Axes: common/frame.h
// (RUB, i.e. glTF +Y up, unless gltf_y_up is off).
//
// "glb" writes scene.glb (and object_<id>.glb); "gltf" writes scene.gltf + scene.bin. The binary
// data is streamed from the field, so memory stays small whatever the field's size.
#pragma once

#include <filesystem>
#include <memory>
#include <vector>

#include "exporters/common/exporter.h"

namespace ccgs::exporters {

std::unique_ptr<Exporter> MakeGlbExporter();
std::unique_ptr<Exporter> MakeGltfExporter();

// Writes `nodes` (objects of `scene`) as one glTF file, GLB when `binary`, else .gltf + .bin.
void WriteSplatGltf(const std::filesystem::path& path, const scene::SceneGraph& scene,
                    const std::vector<const scene::ObjectNode*>& nodes, const ExportOptions& options, bool binary);

}  // namespace ccgs::exporters
