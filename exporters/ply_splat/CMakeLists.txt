# 3DGS splat PLY with labels.
ccgs_add_library(NAME export_ply_splat EXPORT_AS export_ply_splat SOURCES ply_splat_exporter.cc PUBLIC_DEPS ccgs::export_common)
