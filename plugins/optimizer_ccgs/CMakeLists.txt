# The CCGS optimiser: its logic as a library the tests and the benchmark link directly, and the
# plugin module that wraps it.
ccgs_add_library(NAME optimizer_ccgs_core
  SOURCES optimizer_options.cc losses.cc planes.cc initialize.cc gaussian_state.cc densify.cc trainer.cc
  PUBLIC_DEPS ccgs::sdk ccgs::core ccgs::render ccgs::eval)
ccgs_add_plugin(NAME optimizer_ccgs SOURCES optimizer_plugin.cc DEPS ccgs::optimizer_ccgs_core)

ccgs_add_test(NAME optimizer_ccgs_test
  SOURCES losses_test.cc densify_test.cc trainer_test.cc
  DEPS ccgs::optimizer_ccgs_core)

if(CCGS_BUILD_BENCHMARKS)
  ccgs_add_program(NAME bench_optimizer SOURCES bench_optimizer.cc
                   DEPS ccgs::optimizer_ccgs_core ccgs::io ccgs::synth nlohmann_json::nlohmann_json)
endif()
