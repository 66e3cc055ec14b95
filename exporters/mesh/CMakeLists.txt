# Per-object surface meshes: Open3D reconstructs; glTF and PLY are written by ccgs, OBJ and STL
# through assimp.
ccgs_add_library(NAME export_mesh EXPORT_AS export_mesh SOURCES mesh_exporter.cc mesh_gltf.cc PUBLIC_DEPS ccgs::export_common
                 PRIVATE_DEPS ccgs::export_gltf ccgs::io ccgs::algorithms Open3D::Open3D assimp::assimp)
if(CCGS_BUILD_BENCHMARKS)
  # Per-object meshes against a dataset's 3D ground truth: coverage, overhang, Chamfer, time.
  ccgs_add_program(NAME bench_mesh SOURCES bench_mesh.cc
                   DEPS ccgs::export_mesh ccgs::scene ccgs::eval ccgs::io CLI11::CLI11 nlohmann_json::nlohmann_json)
endif()
