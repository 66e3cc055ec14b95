# The run's stage outputs on disk (RESULT/stages/, docs/STAGES.md): written by the run, read by
# `ccgs run --from` and by the compute core's train-only tool. Standard library and JSON only.
ccgs_add_library(NAME stages EXPORT_AS stages
  SOURCES stage_store.cc
  PUBLIC_DEPS ccgs::core ccgs::sdk
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
ccgs_add_test(NAME stages_test SOURCES stage_store_test.cc DEPS ccgs::stages)
