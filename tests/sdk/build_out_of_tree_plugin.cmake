# Installs the SDK component alone into a clean prefix, builds samples/thirdparty_segmenter
# against it, and checks that `ccgs plugins --plugin-dir` lists the plugin and the sample host
# app can run it. Then builds the same plugin with clang (another compiler, same standard
# library: it must load and run) and with -D_GLIBCXX_DEBUG (debug containers change the layout
# of std::vector: it must be refused with one line naming the file and the difference).
# Invoked by ctest with -DSOURCE_DIR -DBINARY_DIR -DWORK_DIR -DCCGS_TOOL -DGENERATOR
# [-DCLANGXX=/usr/bin/clang++].
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/sdk_prefix")
execute_process(COMMAND ${CMAKE_COMMAND} --install "${BINARY_DIR}" --component sdk --prefix "${prefix}"
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "installing the SDK component failed")
endif()
# Nothing but the SDK may be in the prefix: headers under include/ccgs/sdk and the CMake package.
file(GLOB_RECURSE installed RELATIVE "${prefix}" "${prefix}/*")
foreach(f ${installed})
  if(NOT f MATCHES "^include/ccgs/sdk/[a-z0-9_]+\\.h$" AND NOT f MATCHES "^lib/cmake/ccgs_sdk/")
    message(FATAL_ERROR "the SDK component installed something else: ${f}")
  endif()
endforeach()
include("${CMAKE_CURRENT_LIST_DIR}/build_sample.cmake")
set(sample "${SOURCE_DIR}/samples/thirdparty_segmenter")
build_sample("${sample}" "${WORK_DIR}/build")
execute_process(COMMAND "${CCGS_TOOL}" plugins --json --plugin-dir "${WORK_DIR}/build"
                RESULT_VARIABLE rc OUTPUT_VARIABLE listing ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "ccgs plugins failed: ${err}")
endif()
string(JSON count LENGTH "${listing}" plugins)
set(found FALSE)
math(EXPR last "${count} - 1")
foreach(i RANGE ${last})
  string(JSON id GET "${listing}" plugins ${i} id)
  if(id STREQUAL "org.example.segmenter.threshold")
    string(JSON kind GET "${listing}" plugins ${i} kind)
    string(JSON version GET "${listing}" plugins ${i} version)
    if(NOT kind STREQUAL "segmenter" OR NOT version STREQUAL "1.0.0")
      message(FATAL_ERROR "listed with kind ${kind} version ${version}")
    endif()
    set(found TRUE)
  endif()
endforeach()
if(NOT found)
  message(FATAL_ERROR "ccgs plugins --plugin-dir did not list org.example.segmenter.threshold:\n${listing}\n${err}")
endif()
get_filename_component(bin_dir "${CCGS_TOOL}" DIRECTORY)
execute_process(COMMAND "${bin_dir}/ccgs_sample_host_app" segment "${WORK_DIR}/build" org.example.segmenter.threshold
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "found 1 masks" OR NOT out MATCHES "id 1: 256 pixels")
  message(FATAL_ERROR "the sample host app did not segment the square with the plugin:\n${out}\n${err}")
endif()

# The same plugin from clang: another compiler, the same layout facts, so it loads and runs.
if(CLANGXX)
  build_sample("${sample}" "${WORK_DIR}/build_clang" -DCMAKE_CXX_COMPILER=${CLANGXX} -DCMAKE_CXX_COMPILER_LAUNCHER=)
  execute_process(COMMAND "${bin_dir}/ccgs_sample_host_app" segment "${WORK_DIR}/build_clang" org.example.segmenter.threshold
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT out MATCHES "found 1 masks" OR NOT out MATCHES "id 1: 256 pixels")
    message(FATAL_ERROR "the clang-built plugin did not load and segment:\n${out}\n${err}")
  endif()
  execute_process(COMMAND "${CCGS_TOOL}" plugins --json --plugin-dir "${WORK_DIR}/build_clang"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE listing ERROR_VARIABLE err)
  if(NOT listing MATCHES "\"compiler\": \"clang-[0-9]+\"")
    message(FATAL_ERROR "ccgs plugins does not report the clang build:\n${listing}\n${err}")
  endif()
endif()

# Debug containers: refused before anything is created, one line naming the file and the difference.
build_sample("${sample}" "${WORK_DIR}/build_debug" "-DCMAKE_CXX_FLAGS=-D_GLIBCXX_DEBUG")
file(GLOB debug_plugin "${WORK_DIR}/build_debug/*.so")
execute_process(COMMAND "${CCGS_TOOL}" plugins --plugin-dir "${WORK_DIR}/build_debug"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(expected "error: ${debug_plugin} (org.example.segmenter.threshold): refused: built with container mode "
             "_GLIBCXX_DEBUG, this host with none (std::vector is ${DEBUG_VECTOR_SIZE} bytes there, 24 here)\n"
             "error: 1 plugin was refused (see above)\n")
string(CONCAT expected ${expected})
# A refusal makes `ccgs plugins` exit 1.
if(NOT rc EQUAL 1 OR NOT err STREQUAL expected)
  message(FATAL_ERROR "the _GLIBCXX_DEBUG plugin was not refused with the expected line:\n"
                      "expected: ${expected}got:      ${err}\n${out}")
endif()
execute_process(COMMAND "${bin_dir}/ccgs_sample_host_app" segment "${WORK_DIR}/build_debug" org.example.segmenter.threshold
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 1 OR NOT err MATCHES "refused: built with container mode _GLIBCXX_DEBUG")
  message(FATAL_ERROR "the sample host app did not refuse the _GLIBCXX_DEBUG plugin (exit ${rc}):\n${out}\n${err}")
endif()
message(STATUS "out-of-tree plugin built against the installed SDK with gcc and clang, listed by ccgs plugins; "
               "the _GLIBCXX_DEBUG build refused")
