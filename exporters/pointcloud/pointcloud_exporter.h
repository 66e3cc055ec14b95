// Labelled point clouds of the Gaussian centres, for point-cloud tools (Open3D, CloudCompare, PCL,
// Blender): "cloud" writes PLY (x y z float, red green blue uchar, int label) as
// scene_points.ply / object_<id>_points.ply; "pcd" writes PCD in PCL's PointXYZRGBL layout
// (x y z float, rgba and label uint32, binary) as scene.pcd / object_<id>.pcd. Colour is the
// Gaussian's diffuse (SH DC) colour.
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

// PCL PointXYZRGBL, binary: rgba = 0xFF << 24 | r << 16 | g << 8 | b. Written atomically.
void WriteLabelledPcd(const std::filesystem::path& path, const sdk::SegmentedPointCloud& cloud);

}  // namespace ccgs::exporters
