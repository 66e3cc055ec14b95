# The pipeline: scene config (YAML) and the stage runner.
ccgs_add_library(NAME pipeline SOURCES scene_config.cc runner.cc
  PUBLIC_DEPS ccgs::core ccgs::sdk ccgs::plugin
  PRIVATE_DEPS yaml-cpp)
