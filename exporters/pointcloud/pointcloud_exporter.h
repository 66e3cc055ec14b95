// Labelled point clouds of the Gaussian centres, for point-cloud tools (Open3D, CloudCompare, PCL,
// Blender, three.js, loaders.gl): "cloud" writes PLY (x y z float, red green blue uchar, int label,
// and the same id as int scalar_label, the name CloudCompare keeps as a scalar field) as
// scene_points.ply / object_<id>_points.ply; "pcd" writes binary PCD (x y z float, rgb packed as
// PCL does, label uint32) as scene.pcd / object_<id>.pcd. Colour is the Gaussian's diffuse (SH DC)
// colour in display (sRGB) values.
#pragma once

#include <filesystem>
#include <memory>
#include <span>

#include "exporters/common/exporter.h"

namespace ccgs::exporters {

std::unique_ptr<Exporter> MakeCloudPlyExporter();
std::unique_ptr<Exporter> MakePcdExporter();

// The centres, diffuse colours and labels of the Gaussians at `indices`.
sdk::SegmentedPointCloud CentresAsPointCloud(const sdk::GaussianField& field, std::span<const std::uint32_t> indices);

// Binary PCD, x y z rgb label: rgb = 0xFF << 24 | r << 16 | g << 8 | b in a float field, as PCL
// packs it. Written atomically.
void WriteLabelledPcd(const std::filesystem::path& path, const sdk::SegmentedPointCloud& cloud);

}  // namespace ccgs::exporters
