# The `ccgs` tool: main.cc plus one self-registering command_<name>.cc per subcommand.
file(GLOB command_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/command_*.cc")
set(cli_deps ccgs::core ccgs::sdk CLI11::CLI11 nlohmann_json::nlohmann_json)
foreach(concern plugin io synth scene eval pipeline render viewer report run)
  if(TARGET ccgs_${concern})
    list(APPEND cli_deps ccgs::${concern})
  endif()
endforeach()
ccgs_add_program(NAME ccgs_tool OUTPUT_NAME ccgs SOURCES main.cc arguments.cc object_edits.cc command_registry.cc plugin_loading.cc run_pipeline.cc ${command_sources}
                 DEPS ${cli_deps} INSTALL)
target_compile_definitions(ccgs_tool PRIVATE CCGS_VERSION="${PROJECT_VERSION}")
# The tool parses arguments and calls the libraries, where the work is. Its CLI11 templates take a
# third of a cold release build at -O3 (about 9 s per command file on one core), and -O1 builds
# them about 30 % faster; nothing in the tool runs long enough to notice.
target_compile_options(ccgs_tool PRIVATE $<$<CONFIG:Release>:-O1>)
