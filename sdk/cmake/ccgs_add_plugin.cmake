# ccgs_add_plugin(<target> [INSTALL] SOURCES <file>...): a ccgs plugin built against the installed
# SDK (find_package(ccgs_sdk) includes this file). The plugin is a MODULE library that
#   - compiles as C++20 (the SDK's headers need it),
#   - links ccgs::sdk,
#   - hides every symbol but the entry point CCGS_PLUGIN defines (CXX_VISIBILITY_PRESET hidden,
#     VISIBILITY_INLINES_HIDDEN), so its inline functions and templates never bind to the host's,
#   - links its static libraries with -Wl,--exclude-libs,ALL, so a static copy of, say, zlib it
#     brings is its own: the dynamic linker never resolves its calls to the host's copy, nor the
#     host's to it.
# INSTALL installs it where the ccgs of the SDK's prefix looks for plugins (CCGS_SDK_PLUGIN_DIR);
# an SDK-only prefix has no such folder, and the plugin is loaded with `ccgs --plugin-dir`.
function(ccgs_add_plugin target)
  cmake_parse_arguments(ARG "INSTALL" "" "SOURCES" ${ARGN})
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "ccgs_add_plugin(${target}): no SOURCES given")
  endif()
  add_library(${target} MODULE ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ccgs::sdk)
  target_compile_features(${target} PRIVATE cxx_std_20)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF CXX_VISIBILITY_PRESET hidden
                                             VISIBILITY_INLINES_HIDDEN ON)
  if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
    target_link_options(${target} PRIVATE "LINKER:--exclude-libs,ALL")
  endif()
  if(ARG_INSTALL)
    if(CCGS_SDK_PLUGIN_DIR)
      install(TARGETS ${target} LIBRARY DESTINATION "${CCGS_SDK_PLUGIN_DIR}")
    else()
      message(STATUS "${target}: this SDK has no ccgs beside it: load the plugin with ccgs --plugin-dir "
                     "${CMAKE_CURRENT_BINARY_DIR}")
    endif()
  endif()
endfunction()
