# The synthetic scene generator: a procedural room (or a user's mesh) ray cast with Open3D into a
# Replica-layout dataset with full ground truth. Open3D and assimp stay inside the .cc files.
ccgs_add_library(NAME synth EXPORT_AS synth
  SOURCES scene.cc mesh_scene.cc raycaster.cc generate.cc
  PUBLIC_DEPS ccgs::core ccgs::sdk
  PRIVATE_DEPS ccgs::io Open3D::Open3D assimp::assimp)
ccgs_add_test(NAME synth_test SOURCES generate_test.cc DEPS ccgs::synth ccgs::io nlohmann_json::nlohmann_json)
