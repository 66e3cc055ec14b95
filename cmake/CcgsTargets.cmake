# One helper per kind of target, so every library, plugin, test and program is wired the same way.
#
#   ccgs_add_library(NAME core SOURCES a.cc b.cc [CUDA_SOURCES k.cu] [PUBLIC_DEPS ...] [PRIVATE_DEPS ...]
#                    [EXPORT_AS name [PRIVATE_HEADERS x.h ...]])
#       -> shared library target ccgs_<NAME>, alias ccgs::<NAME>, installed. With EXPORT_AS it is
#          part of the installed `ccgs` CMake package as ccgs::<name>, and its folder's headers
#          (but *_impl.h, *_internal.h, tests and PRIVATE_HEADERS) are installed under
#          include/ccgs/<folder>, included as "ccgs/<folder>/<name>.h" from the one include root
#          include/ (cmake/install_headers.cmake); without, only the library is installed.
#   ccgs_add_plugin(NAME segmenter_rgbd SOURCES ... [DEPS ...] [OUTPUT_DIRECTORY dir NO_INSTALL])
#       -> loadable module in lib/ccgs/plugins, hidden symbols but the entry point, installed
#          (test plugins go to their own folder and are not installed)
#   ccgs_add_test(NAME core_test SOURCES ... [DEPS ...] [LABELS ...])
#       -> GoogleTest executable whose tests ctest discovers
#   ccgs_add_program(NAME bench_x SOURCES ... [DEPS ...] [INSTALL])

set(CCGS_WARNING_FLAGS -Wall -Wextra -Wno-unused-parameter)

function(_ccgs_common target)
  target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${CCGS_WARNING_FLAGS}>
                                           $<$<COMPILE_LANGUAGE:CUDA>:--expt-relaxed-constexpr>)
  # In the tree: the source root ("framework/core/check.h") and the installation's include root
  # ("ccgs/framework/core/check.h", through the links of ccgs_include_root); installed: that one
  # root (cmake/install_headers.cmake rewrites the installed copies' includes).
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                              $<BUILD_INTERFACE:${CCGS_TREE_INCLUDE_ROOT}>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  if(CCGS_HAVE_CUDA)
    target_compile_definitions(${target} PUBLIC CCGS_HAVE_CUDA=1)
  endif()
endfunction()

function(ccgs_add_library)
  cmake_parse_arguments(ARG "" "NAME;EXPORT_AS" "SOURCES;CUDA_SOURCES;PUBLIC_DEPS;PRIVATE_DEPS;PRIVATE_HEADERS" ${ARGN})
  set(target ccgs_${ARG_NAME})
  set(sources ${ARG_SOURCES})
  if(CCGS_HAVE_CUDA)
    list(APPEND sources ${ARG_CUDA_SOURCES})
  endif()
  add_library(${target} SHARED ${sources})
  add_library(ccgs::${ARG_NAME} ALIAS ${target})
  _ccgs_common(${target})
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  # Calls inside a library bind to its own functions: a header-only template (Eigen) instantiated
  # both here and in a system library built with other settings (Open3D's Eigen allocates
  # differently) must not mix the two copies in one process.
  target_link_options(${target} PRIVATE -Wl,-Bsymbolic-functions)
  if(CCGS_HAVE_CUDA AND ARG_CUDA_SOURCES)
    set_target_properties(${target} PROPERTIES CUDA_SEPARABLE_COMPILATION OFF)
    target_link_libraries(${target} PRIVATE CUDA::cudart)
  endif()
  if(NOT ARG_EXPORT_AS)
    install(TARGETS ${target} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime)
    return()
  endif()
  if(NOT ARG_EXPORT_AS STREQUAL ARG_NAME)
    add_library(ccgs::${ARG_EXPORT_AS} ALIAS ${target})
  endif()
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${ARG_EXPORT_AS})
  install(TARGETS ${target} EXPORT ccgsTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime)
  file(RELATIVE_PATH folder "${PROJECT_SOURCE_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}")
  set(excluded "_impl\\.h$" "_internal\\.h$" "_test")
  foreach(header ${ARG_PRIVATE_HEADERS})
    string(REPLACE "." "\\." header "${header}")
    list(APPEND excluded "^${header}$")
  endforeach()
  install(CODE "set(SOURCE_DIR \"${CMAKE_CURRENT_SOURCE_DIR}\")
                set(FOLDER \"${folder}\")
                set(INCLUDE_DIR \"${CMAKE_INSTALL_INCLUDEDIR}\")
                set(EXCLUDE \"${excluded}\")
                include(\"${PROJECT_SOURCE_DIR}/cmake/install_headers.cmake\")"
          COMPONENT runtime)
endfunction()

# The tree's copy of the installation's include root: <build>/include/ccgs/{framework,exporters}
# link to the source folders, so code built in the tree (samples/host_app) includes public
# headers exactly as it does against an installation.
function(ccgs_include_root)
  file(MAKE_DIRECTORY "${CCGS_TREE_INCLUDE_ROOT}/ccgs")
  foreach(folder framework exporters)
    if(NOT EXISTS "${CCGS_TREE_INCLUDE_ROOT}/ccgs/${folder}")
      file(CREATE_LINK "${PROJECT_SOURCE_DIR}/${folder}" "${CCGS_TREE_INCLUDE_ROOT}/ccgs/${folder}" SYMBOLIC)
    endif()
  endforeach()
endfunction()

function(ccgs_add_plugin)
  cmake_parse_arguments(ARG "NO_INSTALL" "NAME;OUTPUT_DIRECTORY" "SOURCES;DEPS;DEFINITIONS" ${ARGN})
  set(target ccgs_plugin_${ARG_NAME})
  if(NOT ARG_OUTPUT_DIRECTORY)
    set(ARG_OUTPUT_DIRECTORY "${CCGS_PLUGIN_OUTPUT_DIRECTORY}")
  endif()
  add_library(${target} MODULE ${ARG_SOURCES})
  _ccgs_common(${target})
  target_link_libraries(${target} PRIVATE ccgs::sdk ${ARG_DEPS})
  # A static library linked in stays the plugin's own (as the installed SDK's ccgs_add_plugin does).
  target_link_options(${target} PRIVATE "LINKER:--exclude-libs,ALL")
  target_compile_definitions(${target} PRIVATE ${ARG_DEFINITIONS})
  set_target_properties(${target} PROPERTIES
    OUTPUT_NAME "ccgs_${ARG_NAME}"
    PREFIX "lib"
    LIBRARY_OUTPUT_DIRECTORY "${ARG_OUTPUT_DIRECTORY}"
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    INSTALL_RPATH "$ORIGIN/../..")
  if(NOT ARG_NO_INSTALL)
    install(TARGETS ${target} LIBRARY DESTINATION ${CCGS_PLUGIN_SUBDIR} COMPONENT runtime)
  endif()
endfunction()

function(ccgs_add_test)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS;LABELS" ${ARGN})
  if(NOT CCGS_BUILD_TESTS)
    return()
  endif()
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  _ccgs_common(${ARG_NAME})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} GTest::gtest_main)
  target_compile_definitions(${ARG_NAME} PRIVATE
    CCGS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CCGS_BINARY_DIR="${PROJECT_BINARY_DIR}"
    CCGS_PLUGIN_BUILD_DIR="${CCGS_PLUGIN_OUTPUT_DIRECTORY}")
  gtest_discover_tests(${ARG_NAME} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()

function(ccgs_add_program)
  cmake_parse_arguments(ARG "INSTALL" "NAME;OUTPUT_NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  _ccgs_common(${ARG_NAME})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS})
  if(ARG_OUTPUT_NAME)
    set_target_properties(${ARG_NAME} PROPERTIES OUTPUT_NAME ${ARG_OUTPUT_NAME})
  endif()
  if(ARG_INSTALL)
    install(TARGETS ${ARG_NAME} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
  endif()
endfunction()

# Adds every immediate subfolder of the current source folder that has a CMakeLists.txt, so a new
# plugin or exporter needs no edit outside its own folder.
function(ccgs_add_subfolders)
  file(GLOB children LIST_DIRECTORIES true RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}/*")
  list(SORT children)
  foreach(child ${children})
    if(IS_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/${child}" AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${child}/CMakeLists.txt")
      add_subdirectory(${child})
    endif()
  endforeach()
endfunction()
