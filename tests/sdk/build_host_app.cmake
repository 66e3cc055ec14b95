# Installs the whole tree into a clean prefix, checks that only public headers are there and that
# no test helper is installed, builds samples/host_app against the installed `ccgs` package alone
# (find_package(ccgs), nothing from the build tree) with gcc and with clang, runs it (a generated
# room end to end, GLB per object) and compares its result folder with the installed `ccgs run`'s
# on the same config written as a file.
# Invoked by ctest with -DSOURCE_DIR -DBINARY_DIR -DWORK_DIR -DGENERATOR [-DCLANGXX=...]
# [-DSANITIZER_RUNTIME=libasan.so: the tree is an ASan build, so the app runs with it preloaded].
cmake_policy(SET CMP0057 NEW)  # if(IN_LIST)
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
  if(h MATCHES "_impl\\.h$|_internal\\.h$|_test|elf_check\\.h$|\\.cuh$|^ccgs/tests/")
    message(FATAL_ERROR "an internal header was installed: include/${h}")
  endif()
endforeach()
# One include root: every quoted include of an installed header names a header installed under
# <prefix>/include (so "ccgs/framework/core/check.h", never "framework/core/check.h").
set(unresolved)
foreach(h ${headers})
  file(STRINGS "${prefix}/include/${h}" lines REGEX "^#include \"")
  foreach(line ${lines})
    string(REGEX REPLACE "^#include \"([^\"]+)\".*" "\\1" included "${line}")
    if(NOT included MATCHES "^ccgs/" OR NOT EXISTS "${prefix}/include/${included}")
      list(APPEND unresolved "include/${h}: ${included}")
    endif()
  endforeach()
endforeach()
list(LENGTH headers header_count)
if(unresolved OR header_count LESS 50)
  string(REPLACE ";" "\n  " unresolved "${unresolved}")
  message(FATAL_ERROR "${header_count} installed headers; includes that do not resolve inside <prefix>/include:\n  ${unresolved}")
endif()
file(GLOB_RECURSE test_libraries "${prefix}/*test_support*")
if(test_libraries)
  message(FATAL_ERROR "a test helper was installed: ${test_libraries}")
endif()
foreach(h ccgs/framework/plugin/plugin_host.h ccgs/framework/plugin/search_path.h ccgs/framework/core/check.h
          ccgs/framework/pipeline/runner.h ccgs/framework/run/run.h ccgs/framework/run/generate_dataset.h
          ccgs/framework/report/run_report.h ccgs/sdk/sdk.h)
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
# The same config as a file, for `ccgs run`: the host's result folder must have the same structure.
function(list_tree dir out_var)
  file(GLOB_RECURSE files LIST_DIRECTORIES false RELATIVE "${dir}" "${dir}/*")
  list(SORT files)
  set(${out_var} "${files}" PARENT_SCOPE)
endfunction()
foreach(compiler ${compilers})
  set(extra)
  if(compiler STREQUAL "clang")
    set(extra -DCMAKE_CXX_COMPILER=${CLANGXX} -DCMAKE_CXX_COMPILER_LAUNCHER=)
  endif()
  # The installed example, configured against the prefix alone.
  build_sample("${prefix}/share/ccgs/examples/host_app" "${WORK_DIR}/${compiler}" ${extra})
  # One stage through the host alone: min_region 0.05 merges the specks at the square's corners
  # (the square is 8% of the frame).
  execute_process(COMMAND ${run_app} "${WORK_DIR}/${compiler}/ccgs_sample_host_app" segment "${prefix}/lib/ccgs/plugins"
                          org.ccgs.segmenter.rgbd min_region=0.05
                  RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT stdout MATCHES "org.ccgs.segmenter.rgbd found 2 masks in frame 'square'\n  id 1: 2816 pixels, score 1.00\n  id 2: 256 pixels, score 1.00\n")
    message(FATAL_ERROR "host_app (${compiler}) did not run the installed rgbd segmenter:\n${stdout}\n${err}")
  endif()
  # A bad option is refused by the host before the plugin is created, naming key and range.
  execute_process(COMMAND ${run_app} "${WORK_DIR}/${compiler}/ccgs_sample_host_app" segment "${prefix}/lib/ccgs/plugins"
                          org.ccgs.segmenter.rgbd blur=11
                  RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE err)
  if(NOT rc EQUAL 1 OR NOT err STREQUAL
     "error: plugin 'org.ccgs.segmenter.rgbd': option 'blur' must be a number in [0, 10], got '11'\n")
    message(FATAL_ERROR "host_app (${compiler}) did not refuse blur=11 as expected (exit ${rc}):\n${stdout}\n${err}")
  endif()
  # The whole pipeline on a generated room.
  set(out "${WORK_DIR}/${compiler}/run")
  execute_process(COMMAND ${run_app} "${WORK_DIR}/${compiler}/ccgs_sample_host_app" run "${out}" iterations=60
                  RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT stdout MATCHES "generated 16 frames" OR NOT stdout MATCHES "result in ")
    message(FATAL_ERROR "host_app (${compiler}) did not run the pipeline (exit ${rc}):\n${stdout}\n${err}")
  endif()
  list_tree("${out}/result" host_files)
  foreach(f summary.json report.html progress.jsonl field.ply field.field.json segmented_cloud.ply export/objects.json)
    if(NOT f IN_LIST host_files)
      message(FATAL_ERROR "host_app (${compiler}): ${f} is missing from the result folder:\n${host_files}")
    endif()
  endforeach()
  list(FILTER host_files INCLUDE REGEX "^export/.*\\.glb$")
  list(LENGTH host_files glb_count)
  if(glb_count LESS 2)
    message(FATAL_ERROR "host_app (${compiler}): expected a GLB per object, found ${glb_count}")
  endif()
  # A bad option is refused by the host before any stage runs, naming the key and the range.
  execute_process(COMMAND ${run_app} "${WORK_DIR}/${compiler}/ccgs_sample_host_app" run "${WORK_DIR}/${compiler}/bad"
                          iterations=-3
                  RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE err)
  if(NOT rc EQUAL 1 OR NOT err MATCHES "'optimizer.options.iterations'")
    message(FATAL_ERROR "host_app (${compiler}) did not refuse iterations=-3 as expected (exit ${rc}):\n${stdout}\n${err}")
  endif()
  if(EXISTS "${WORK_DIR}/${compiler}/bad/result")
    message(FATAL_ERROR "host_app (${compiler}): a refused run left a result folder")
  endif()
endforeach()

# `ccgs run` from the install on the same config, written as a file: the same result structure.
set(out "${WORK_DIR}/gcc/run")
file(WRITE "${out}/scene.yaml" "dataset:\n  path: scene\n  test_every: 4\noutput: result_cli\n"
     "segmenter:\n  plugin: org.ccgs.segmenter.noisy_gt\n  options:\n    gt_dir: ${out}/scene\n"
     "pointmap:\n  plugin: org.ccgs.pointmap.depth\nassociator:\n  plugin: org.ccgs.associator.pointmap\n"
     "optimizer:\n  plugin: org.ccgs.optimizer.ccgs\n  options:\n    device: cpu\n    iterations: 60\n"
     "export:\n  formats: [glb]\n  per_object: true\n")
execute_process(COMMAND ${run_app} "${prefix}/bin/ccgs" run --quiet "${out}/scene.yaml"
                RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "ccgs run on the host's config failed (exit ${rc}):\n${stdout}\n${err}")
endif()
list_tree("${out}/result" host_files)
list_tree("${out}/result_cli" cli_files)
if(NOT host_files STREQUAL cli_files)
  message(FATAL_ERROR "the host's result folder differs from `ccgs run`'s:\nhost: ${host_files}\nccgs: ${cli_files}")
endif()
message(STATUS "host_app built against the installed ccgs package with: ${compilers}; result folder as `ccgs run`'s")
