# glTF / GLB with KHR_gaussian_splatting, streamed from the field (tinygltf is used only to read back).
ccgs_add_library(NAME export_gltf SOURCES gltf_exporter.cc PUBLIC_DEPS ccgs::export_common
                 PRIVATE_DEPS nlohmann_json::nlohmann_json)
