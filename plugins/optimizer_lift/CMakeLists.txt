# The field-lifting stage: segments an existing 3DGS field by a blend-weight vote over the
# training views, optionally refined by the CCGS trainer with geometry frozen. Its logic is a
# library the tests and the benchmark link directly; the library, its test and the benchmark are
# part of the compute core (the vote runs on CUDA when it is built).
ccgs_add_library(NAME optimizer_lift_core
  SOURCES field_vote.cc identity_refine.cc lift.cc
  PUBLIC_DEPS ccgs::sdk ccgs::core ccgs::render ccgs::field_file ccgs::optimizer_ccgs_core
  PRIVATE_DEPS ccgs::algorithms)
if(NOT CCGS_COMPUTE_CORE_ONLY)
  ccgs_add_plugin(NAME optimizer_lift SOURCES plugin.cc DEPS ccgs::optimizer_lift_core)
endif()

ccgs_add_test(NAME optimizer_lift_test SOURCES field_vote_test.cc identity_refine_test.cc
  DEPS ccgs::optimizer_lift_core)

if(CCGS_BUILD_BENCHMARKS)
  ccgs_add_program(NAME bench_lift SOURCES bench_lift.cc DEPS ccgs::optimizer_lift_core nlohmann_json::nlohmann_json)
endif()
