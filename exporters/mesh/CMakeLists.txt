# Per-object surface meshes: Open3D reconstructs, assimp writes.
ccgs_add_library(NAME export_mesh SOURCES mesh_exporter.cc PUBLIC_DEPS ccgs::export_common
                 PRIVATE_DEPS ccgs::io Open3D::Open3D assimp::assimp)
