# Cross-cutting tests: plugin loading and every refusal, the scene config, the runner driven
# through test plugins, the `ccgs` tool, and the out-of-tree plugin built against the installed SDK.
add_subdirectory(support)
add_subdirectory(plugins)
foreach(folder exporters pipeline catalogue browser presets scripts)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${folder}/CMakeLists.txt")
    add_subdirectory(${folder})
  endif()
endforeach()

set(test_plugin_definitions
  CCGS_TEST_GOOD_PLUGINS="${CMAKE_CURRENT_BINARY_DIR}/plugins/good"
  CCGS_TEST_BAD_PLUGINS="${CMAKE_CURRENT_BINARY_DIR}/plugins/bad"
  CCGS_TEST_THROWING_PLUGINS="${CMAKE_CURRENT_BINARY_DIR}/plugins/throwing"
  CCGS_TEST_CRASHING_PLUGINS="${CCGS_TEST_CRASHING_PLUGINS}"
  CCGS_TOOL="$<TARGET_FILE:ccgs_tool>")

ccgs_add_test(NAME host_test
  SOURCES host/plugin_host_test.cc host/scene_config_test.cc host/runner_test.cc host/cli_test.cc
  DEPS ccgs::plugin ccgs::pipeline ccgs::test_support nlohmann_json::nlohmann_json)
target_compile_definitions(host_test PRIVATE ${test_plugin_definitions})
add_dependencies(host_test ccgs_test_plugins ccgs_tool)

ccgs_add_test(NAME plugin_static_library_test SOURCES host/plugin_static_library_test.cc
              DEPS ccgs::plugin ccgs_test_codec_shared)
target_compile_definitions(plugin_static_library_test PRIVATE
  CCGS_TEST_CODEC_SEALED_PLUGINS="${CCGS_TEST_CODEC_SEALED_PLUGINS}"
  CCGS_TEST_CODEC_LEAKY_PLUGINS="${CCGS_TEST_CODEC_LEAKY_PLUGINS}")
add_dependencies(plugin_static_library_test ccgs_plugin_test_codec_sealed ccgs_plugin_test_codec_leaky)

# The out-of-tree sample: install the SDK component alone into a clean prefix, build the sample
# against it with find_package(ccgs_sdk), and check that `ccgs plugins --plugin-dir` lists it.
if(CCGS_BUILD_SAMPLES)
  # clang from Debian builds the sample a second time (scripts/bootstrap installs it).
  find_program(CCGS_TEST_CLANGXX NAMES clang++ clang++-14)
  # sizeof(std::__debug::vector<float>) on this standard library, for the refusal's exact text.
  if(NOT DEFINED CACHE{CCGS_DEBUG_VECTOR_SIZE})
    file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/debug_vector_size.cc"
         "#include <vector>\nint main() { return sizeof(std::vector<float>); }\n")
    try_run(run_rc compile_ok "${CMAKE_CURRENT_BINARY_DIR}/debug_vector_size"
            "${CMAKE_CURRENT_BINARY_DIR}/debug_vector_size.cc" COMPILE_DEFINITIONS -D_GLIBCXX_DEBUG)
    set(CCGS_DEBUG_VECTOR_SIZE "${run_rc}" CACHE INTERNAL "sizeof(std::vector) under _GLIBCXX_DEBUG")
  endif()
  add_test(NAME sdk_out_of_tree_plugin
           COMMAND ${CMAKE_COMMAND}
             -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
             -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/out_of_tree -DCCGS_TOOL=$<TARGET_FILE:ccgs_tool>
             -DGENERATOR=${CMAKE_GENERATOR} -DCLANGXX=${CCGS_TEST_CLANGXX}
             -DDEBUG_VECTOR_SIZE=${CCGS_DEBUG_VECTOR_SIZE}
             -P ${CMAKE_CURRENT_SOURCE_DIR}/sdk/build_out_of_tree_plugin.cmake)
  set_tests_properties(sdk_out_of_tree_plugin PROPERTIES TIMEOUT 300 LABELS sdk)
  # The host package: install everything into a clean prefix, build samples/host_app against it.
  # In an AddressSanitizer build the installed libraries need the compiler's ASan runtime first in
  # the process, which an application built without -fsanitize does not link (and clang's own
  # runtime cannot stand in for gcc's): the test then preloads it, as ASan itself asks.
  set(sanitizer_runtime "")
  if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[a-z,]*address")
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                    OUTPUT_VARIABLE sanitizer_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
  endif()
  add_test(NAME host_package_app
           COMMAND ${CMAKE_COMMAND}
             -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
             -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/host_package -DGENERATOR=${CMAKE_GENERATOR}
             -DCLANGXX=${CCGS_TEST_CLANGXX} -DSANITIZER_RUNTIME=${sanitizer_runtime}
             -P ${CMAKE_CURRENT_SOURCE_DIR}/sdk/build_host_app.cmake)
  set_tests_properties(host_package_app PROPERTIES TIMEOUT 900 LABELS sdk)
endif()

# The SDK's option schema on its own (header-only, no framework).
ccgs_add_test(NAME sdk_options_test SOURCES sdk/options_test.cc DEPS ccgs::sdk)
