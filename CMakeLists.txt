# ccgs: consistent, compact 3D Gaussian segmentation fields from posed image sequences.
cmake_minimum_required(VERSION 3.22)
project(ccgs VERSION 0.1.0 DESCRIPTION "Consistent and compact 3D Gaussian segmentation fields"
        LANGUAGES C CXX)

set(CCGS_WITH_CUDA "AUTO" CACHE STRING "Build the CUDA back end: AUTO (when nvcc is found), ON or OFF")
set_property(CACHE CCGS_WITH_CUDA PROPERTY STRINGS AUTO ON OFF)
option(CCGS_COMPUTE_CORE_ONLY
       "Build only the compute core: SDK, framework/core, render and eval metrics, and the optimiser's training loop, with their tests and benchmarks (header-only dependencies; no OpenCV, Open3D, assimp or Boost)"
       OFF)
option(CCGS_BUILD_TESTS "Build the tests" ON)
option(CCGS_BUILD_BENCHMARKS "Build the benchmark programs" ON)
option(CCGS_BUILD_SAMPLES "Build the in-tree samples" ON)
option(CCGS_BUILD_FUZZERS "Build the libFuzzer harnesses in fuzz/ (clang; see scripts/fuzz)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(CcgsTargets)
include(CcgsDependencies)
set(CCGS_TREE_INCLUDE_ROOT "${CMAKE_BINARY_DIR}/include")
ccgs_include_root()

# The build tree mirrors the install tree (bin/, lib/, lib/ccgs/plugins/) so the tool finds its
# plugins relative to itself in both.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CCGS_PLUGIN_SUBDIR "${CMAKE_INSTALL_LIBDIR}/ccgs/plugins")
set(CCGS_PLUGIN_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CCGS_PLUGIN_SUBDIR}")
file(RELATIVE_PATH CCGS_PLUGIN_DIR_FROM_BIN "/prefix/${CMAKE_INSTALL_BINDIR}" "/prefix/${CCGS_PLUGIN_SUBDIR}")
file(RELATIVE_PATH CCGS_PLUGIN_DIR_FROM_LIB "/prefix/${CMAKE_INSTALL_LIBDIR}" "/prefix/${CCGS_PLUGIN_SUBDIR}")
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)

if(CCGS_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(sdk)
add_subdirectory(framework)
if(NOT CCGS_COMPUTE_CORE_ONLY)
  add_subdirectory(plugins)
  add_subdirectory(exporters)
  # The installed host package: find_package(ccgs) (see cmake/ccgsConfig.cmake.in).
  include(CMakePackageConfigHelpers)
  set(CCGS_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/ccgs")
  install(EXPORT ccgsTargets NAMESPACE ccgs:: DESTINATION ${CCGS_CMAKE_DIR} COMPONENT runtime)
  configure_package_config_file(cmake/ccgsConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/ccgsConfig.cmake"
                                INSTALL_DESTINATION ${CCGS_CMAKE_DIR} PATH_VARS CCGS_PLUGIN_SUBDIR)
  write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/ccgsConfigVersion.cmake"
                                   VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/ccgsConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/ccgsConfigVersion.cmake"
          DESTINATION ${CCGS_CMAKE_DIR} COMPONENT runtime)
  if(CCGS_BUILD_SAMPLES)
    add_subdirectory(samples)
  endif()
  if(CCGS_BUILD_TESTS)
    add_subdirectory(tests)
  endif()
  if(CCGS_BUILD_FUZZERS)
    add_subdirectory(fuzz)
  endif()
else()
  # The optimiser's training loop and the lifting vote, their tests and benchmarks are part of the
  # compute core.
  add_subdirectory(plugins/optimizer_ccgs)
  add_subdirectory(plugins/optimizer_lift)
endif()

# The dependency rules of docs/ARCHITECTURE.md, checked by a test on the target graph.
if(CCGS_BUILD_TESTS AND NOT CCGS_COMPUTE_CORE_ONLY)
  include(CcgsDependencyGraph)
  ccgs_write_dependency_graph("${CMAKE_CURRENT_BINARY_DIR}/dependency_graph.txt")
  add_test(NAME dependency_rules COMMAND ${CMAKE_COMMAND} -DGRAPH=${CMAKE_CURRENT_BINARY_DIR}/dependency_graph.txt
                                         -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/check_dependencies.cmake)
  # The check itself: a graph that breaks three rules is refused, naming each.
  file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/dependency_graph_broken.txt"
       "ccgs_core SHARED_LIBRARY framework/core: ccgs_sdk\n"
       "ccgs_optimizer_ccgs_core SHARED_LIBRARY plugins/optimizer_ccgs: ccgs_core ccgs_eval\n"
       "ccgs_render SHARED_LIBRARY framework/render: ccgs_core ccgs_scene\n"
       "bench_x EXECUTABLE plugins/x: ccgs_core ccgs_test_support\n")
  add_test(NAME dependency_rules_refuse COMMAND ${CMAKE_COMMAND} -DMIN_TARGETS=1
                                                -DGRAPH=${CMAKE_CURRENT_BINARY_DIR}/dependency_graph_broken.txt
                                                -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/check_dependencies.cmake)
  set_tests_properties(dependency_rules_refuse PROPERTIES PASS_REGULAR_EXPRESSION
    "ccgs_optimizer_ccgs_core \\(plugins/optimizer_ccgs\\) may not link ccgs_eval.*ccgs_render \\(framework/render\\) may not link ccgs_scene.*bench_x \\(plugins/x\\) links the test helpers")
endif()

message(STATUS "ccgs ${PROJECT_VERSION}: CUDA back end ${CCGS_HAVE_CUDA}, compute core only ${CCGS_COMPUTE_CORE_ONLY}")
