# glTF / GLB with KHR_gaussian_splatting, streamed from the field (tinygltf is used only to read
# back), and the glTF container, layout and object-id metadata every glTF file ccgs writes shares.
ccgs_add_library(NAME export_gltf EXPORT_AS export_gltf SOURCES gltf_exporter.cc gltf_document.cc
                 PUBLIC_DEPS ccgs::export_common nlohmann_json::nlohmann_json)
