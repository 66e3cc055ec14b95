# build_sample(SOURCE BINARY [cache args...]): configures SOURCE into BINARY against `prefix` alone
# (no package registry) and builds it, failing the test with cmake's output when either step fails.
# Included by the scripts that build the samples against an installed package.
function(build_sample source binary)
  execute_process(COMMAND ${CMAKE_COMMAND} -S "${source}" -B "${binary}" -G "${GENERATOR}"
                          -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
                          -DCMAKE_BUILD_TYPE=Release ${ARGN}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "configuring ${source} into ${binary} failed:\n${out}\n${err}")
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} --build "${binary}" RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "building ${binary} failed:\n${out}\n${err}")
  endif()
endfunction()
