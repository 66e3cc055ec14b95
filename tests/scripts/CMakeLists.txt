# The project's scripts as a user runs them.
if(CCGS_BUILD_BENCHMARKS AND TARGET bench_optimizer)
  add_test(NAME check_cuda_dry_run
           COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/check_cuda_dry_run.sh" "${PROJECT_SOURCE_DIR}"
                   "${PROJECT_BINARY_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/check_cuda_dry_run")
  set_tests_properties(check_cuda_dry_run PROPERTIES TIMEOUT 600)
endif()
