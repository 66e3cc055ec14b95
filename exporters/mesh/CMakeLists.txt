# Per-object surface meshes: Open3D reconstructs; glTF and PLY are written by ccgs, OBJ and STL
# through assimp.
ccgs_add_library(NAME export_mesh EXPORT_AS export_mesh SOURCES mesh_exporter.cc mesh_gltf.cc PUBLIC_DEPS ccgs::export_common
                 PRIVATE_DEPS ccgs::export_gltf ccgs::io Open3D::Open3D assimp::assimp)
