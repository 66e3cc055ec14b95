# Installs the whole tree into a clean prefix, checks that only public headers are there, builds
# samples/host_app against the installed `ccgs` package alone (find_package(ccgs), nothing from the
# build tree), with gcc and with clang, and runs it on the installed rgbd segmenter.
# Invoked by ctest with -DSOURCE_DIR -DBINARY_DIR -DWORK_DIR -DGENERATOR [-DCLANGXX=...]
# [-DSANITIZER_RUNTIME=libasan.so: the tree is an ASan build, so the app runs with it preloaded].
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")
execute_process(COMMAND ${CMAKE_COMMAND} --install "${BINARY_DIR}" --prefix "${prefix}"
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "installing ccgs failed:\n${err}")
endif()
# Internal headers stay out of the install.
file(GLOB_RECURSE headers RELATIVE "${prefix}/include" "${prefix}/include/*.h")
foreach(h ${headers})
  if(h MATCHES "_impl\\.h$|_internal\\.h$|_test|elf_check\\.h$|\\.cuh$")
    message(FATAL_ERROR "an internal header was installed: include/${h}")
  endif()
endforeach()
foreach(h ccgs/framework/plugin/plugin_host.h ccgs/framework/core/check.h ccgs/framework/pipeline/runner.h
          ccgs/sdk/sdk.h)
  if(NOT EXISTS "${prefix}/include/${h}")
    message(FATAL_ERROR "a public header is missing from the install: include/${h}")
  endif()
endforeach()
if(NOT EXISTS "${prefix}/share/ccgs/examples/host_app/host_app.cc")
  message(FATAL_ERROR "the host_app example is not installed")
endif()

include("${CMAKE_CURRENT_LIST_DIR}/build_sample.cmake")
set(compilers gcc)
if(CLANGXX)
  list(APPEND compilers clang)
endif()
set(run_app)
if(SANITIZER_RUNTIME)
  set(run_app ${CMAKE_COMMAND} -E env LD_PRELOAD=${SANITIZER_RUNTIME})
endif()
foreach(compiler ${compilers})
  set(extra)
  if(compiler STREQUAL "clang")
    set(extra -DCMAKE_CXX_COMPILER=${CLANGXX} -DCMAKE_CXX_COMPILER_LAUNCHER=)
  endif()
  # The installed example, configured against the prefix alone.
  build_sample("${prefix}/share/ccgs/examples/host_app" "${WORK_DIR}/${compiler}" ${extra})
  # min_region 0.05 merges the specks at the square's corners (the square is 8% of the frame).
  execute_process(COMMAND ${run_app} "${WORK_DIR}/${compiler}/ccgs_sample_host_app" "${prefix}/lib/ccgs/plugins"
                          org.ccgs.segmenter.rgbd min_region=0.05
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT out MATCHES "org.ccgs.segmenter.rgbd found 2 masks in frame 'square'\n  id 1: 2816 pixels, score 1.00\n  id 2: 256 pixels, score 1.00\n")
    message(FATAL_ERROR "host_app (${compiler}) did not run the installed rgbd segmenter:\n${out}\n${err}")
  endif()
  # A bad option is refused by the host before the plugin is created, naming key and range.
  execute_process(COMMAND ${run_app} "${WORK_DIR}/${compiler}/ccgs_sample_host_app" "${prefix}/lib/ccgs/plugins"
                          org.ccgs.segmenter.rgbd blur=11
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 1 OR NOT err STREQUAL
     "error: plugin 'org.ccgs.segmenter.rgbd': option 'blur' must be a number in [0, 10], got '11'\n")
    message(FATAL_ERROR "host_app (${compiler}) did not refuse blur=11 as expected (exit ${rc}):\n${out}\n${err}")
  endif()
endforeach()
message(STATUS "host_app built against the installed ccgs package with: ${compilers}")
