# `ccgs view`: the local HTTP server (cpp-httplib), the scene it serves, and the web page with its
# splat renderer (PlayCanvas's engine from npm, installed by scripts/install_viewer). The page and the
# renderer are copied to <build>/share/ccgs/viewer and installed to <prefix>/share/ccgs/viewer, so
# the viewer needs no network.
find_package(PkgConfig REQUIRED)
pkg_check_modules(httplib REQUIRED IMPORTED_TARGET cpp-httplib)

set(CCGS_VIEWER_NODE_MODULES "${PROJECT_SOURCE_DIR}/.deps/viewer/node_modules" CACHE PATH
    "node_modules folder holding playcanvas (scripts/install_viewer fills it)")
set(viewer_subdir "${CMAKE_INSTALL_DATADIR}/ccgs/viewer")
set(viewer_out "${CMAKE_BINARY_DIR}/${viewer_subdir}")
file(RELATIVE_PATH viewer_dir_from_bin "/prefix/${CMAKE_INSTALL_BINDIR}" "/prefix/${viewer_subdir}")

# The page: copied at configure time (editing a file re-runs the configure step).
file(GLOB_RECURSE web_files RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}/web" CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/web/*")
foreach(f ${web_files})
  configure_file("web/${f}" "${viewer_out}/${f}" COPYONLY)
endforeach()
# The renderer: only the module files the page imports (see the import map in web/index.html).
set(vendor_files "playcanvas/build/playcanvas.min.mjs" "playcanvas/LICENSE")
foreach(f ${vendor_files})
  if(EXISTS "${CCGS_VIEWER_NODE_MODULES}/${f}")
    get_filename_component(name "${f}" NAME)
    configure_file("${CCGS_VIEWER_NODE_MODULES}/${f}" "${viewer_out}/vendor/${name}" COPYONLY)
  else()
    message(WARNING "ccgs view: ${CCGS_VIEWER_NODE_MODULES}/${f} is missing; run scripts/install_viewer and "
                    "reconfigure, or `ccgs view` will say its renderer is missing")
  endif()
endforeach()
install(DIRECTORY "${viewer_out}/" DESTINATION "${viewer_subdir}" COMPONENT runtime)

ccgs_add_library(NAME viewer
  SOURCES viewer_scene.cc viewer_server.cc
  PUBLIC_DEPS ccgs::core ccgs::scene nlohmann_json::nlohmann_json
  PRIVATE_DEPS ccgs::io ccgs::report PkgConfig::httplib)
target_compile_definitions(ccgs_viewer PRIVATE CCGS_VIEWER_DIR_FROM_BIN="${viewer_dir_from_bin}")

ccgs_add_test(NAME viewer_test SOURCES viewer_test.cc DEPS ccgs::viewer ccgs::scene PkgConfig::httplib)
