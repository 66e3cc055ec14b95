# The scene graph over a Gaussian segmentation field, its edits, and the field file (3DGS PLY with
# labels). Exporters (exporters/) read a SceneGraph.
ccgs_add_library(NAME scene
  SOURCES scene_graph.cc sh_rotation.cc field_ply.cc field_from_point_cloud.cc ply_stream.cc
  PUBLIC_DEPS ccgs::core ccgs::sdk ccgs::io
  PRIVATE_DEPS Eigen3::Eigen nlohmann_json::nlohmann_json)
ccgs_add_test(NAME scene_test SOURCES scene_graph_test.cc sh_rotation_test.cc field_ply_test.cc
              DEPS ccgs::scene ccgs::io)
