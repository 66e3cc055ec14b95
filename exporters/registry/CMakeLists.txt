# The registry of built-in exporters, ExportScene and objects.json. Also linked into the `ccgs`
# tool (framework/cli is configured before exporters/, so the link is added from here).
ccgs_add_library(NAME exporters EXPORT_AS exporters SOURCES registry.cc
  PUBLIC_DEPS ccgs::export_common
  PRIVATE_DEPS ccgs::export_ply_splat ccgs::export_gltf ccgs::export_pointcloud ccgs::export_mesh ccgs::export_spz ccgs::export_sog
               nlohmann_json::nlohmann_json)
if(TARGET ccgs_tool)
  target_link_libraries(ccgs_tool PRIVATE ccgs::exporters ccgs::export_pointcloud)
endif()
if(CCGS_BUILD_BENCHMARKS)
  ccgs_add_program(NAME bench_export SOURCES bench_export.cc
                   DEPS ccgs::exporters ccgs::export_sog ccgs::scene ccgs::core CLI11::CLI11 nlohmann_json::nlohmann_json)
endif()
