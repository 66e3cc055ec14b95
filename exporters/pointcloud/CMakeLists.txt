# Labelled point clouds: PLY and PCD.
ccgs_add_library(NAME export_pointcloud EXPORT_AS export_pointcloud SOURCES pointcloud_exporter.cc PUBLIC_DEPS ccgs::export_common ccgs::io)
