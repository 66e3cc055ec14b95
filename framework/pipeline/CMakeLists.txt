# The pipeline: the scene config (YAML), presets, stage contracts and the stage runner.
ccgs_add_library(NAME pipeline EXPORT_AS pipeline SOURCES scene_config.cc presets.cc runner.cc stage_contract.cc stage_cache.cc
          stage_isolation.cc stage_outputs.cc
  PUBLIC_DEPS ccgs::core ccgs::sdk ccgs::plugin ccgs::io ccgs::stages ccgs::scene
  PRIVATE_DEPS yaml-cpp)
ccgs_add_test(NAME pipeline_contract_test SOURCES stage_contract_test.cc DEPS ccgs::pipeline)
ccgs_add_test(NAME pipeline_isolation_test SOURCES stage_outputs_test.cc stage_isolation_test.cc DEPS ccgs::pipeline)
