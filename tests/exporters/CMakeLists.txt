# Exporter round trips, real third-party readers (Open3D, tinygltf, assimp, the npm tools that
# scripts/install_export_readers puts in .deps/node, CloudCompare and Blender from Debian: skipped
# with a message when absent).
ccgs_add_test(NAME export_roundtrip_test SOURCES export_roundtrip_test.cc
              DEPS ccgs::exporters ccgs::export_gltf ccgs::scene ccgs::io TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json)
ccgs_add_test(NAME export_third_party_test SOURCES third_party_readers_test.cc
              DEPS ccgs::exporters ccgs::scene ccgs::io nlohmann_json::nlohmann_json)
ccgs_add_test(NAME export_open3d_test SOURCES open3d_reader_test.cc DEPS ccgs::exporters ccgs::scene Open3D::Open3D)
ccgs_add_test(NAME export_mesh_test SOURCES mesh_export_test.cc
              DEPS ccgs::exporters ccgs::export_mesh ccgs::scene ccgs::io TinyGLTF::TinyGLTF)
if(TARGET ccgs_tool)
  ccgs_add_test(NAME export_cli_test SOURCES cli_export_edit_test.cc DEPS ccgs::scene ccgs::io nlohmann_json::nlohmann_json)
  target_compile_definitions(export_cli_test PRIVATE CCGS_TOOL="$<TARGET_FILE:ccgs_tool>")
  add_dependencies(export_cli_test ccgs_tool)
endif()
find_package(ZLIB REQUIRED)
ccgs_add_test(NAME export_spz_test SOURCES spz_export_test.cc DEPS ccgs::exporters ccgs::export_spz ccgs::scene ZLIB::ZLIB)
find_package(PkgConfig REQUIRED)
pkg_check_modules(WEBP_DECODE REQUIRED IMPORTED_TARGET libwebp)
ccgs_add_test(NAME export_sog_test SOURCES sog_export_test.cc
              DEPS ccgs::exporters ccgs::export_sog ccgs::scene PkgConfig::WEBP_DECODE nlohmann_json::nlohmann_json)
