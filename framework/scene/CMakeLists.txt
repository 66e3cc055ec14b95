# The scene graph over a Gaussian segmentation field, its edits, and the field file (3DGS PLY with
# labels). Exporters (exporters/) read a SceneGraph. The field file and camera lists need only the
# PLY tables and JSON: that part is its own library, built by the compute core too.
ccgs_add_library(NAME field_file EXPORT_AS field_file
  SOURCES field_check.cc field_ply.cc field_from_point_cloud.cc ply_stream.cc camera_list.cc up_axis.cc
  PUBLIC_DEPS ccgs::core ccgs::sdk ccgs::io_base
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
if(CCGS_COMPUTE_CORE_ONLY)
  return()
endif()
ccgs_add_library(NAME scene EXPORT_AS scene
  SOURCES scene_graph.cc sh_rotation.cc object_cleaning.cc
  PUBLIC_DEPS ccgs::core ccgs::sdk ccgs::io ccgs::field_file
  PRIVATE_DEPS ccgs::algorithms Eigen3::Eigen nlohmann_json::nlohmann_json)
ccgs_add_test(NAME scene_test SOURCES scene_graph_test.cc sh_rotation_test.cc field_ply_test.cc camera_list_test.cc up_axis_test.cc object_cleaning_test.cc
              DEPS ccgs::scene ccgs::io ccgs::algorithms)
# Per-object cleaning against a dataset's 3D ground truth (mIoU_3D, box volumes): a benchmark.
if(CCGS_BUILD_BENCHMARKS)
  ccgs_add_program(NAME bench_clean SOURCES bench_clean.cc
                   DEPS ccgs::scene ccgs::eval ccgs::io CLI11::CLI11 nlohmann_json::nlohmann_json)
endif()
