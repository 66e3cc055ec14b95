# The controllers: a run as one transaction (framework/run/run.h) and dataset generation, called by
# `ccgs` and by host applications (installed as ccgs::run, with headers).
ccgs_add_library(NAME run EXPORT_AS run SOURCES run.cc run_outputs.cc generate_dataset.cc
  PUBLIC_DEPS ccgs::core ccgs::sdk ccgs::plugin ccgs::pipeline ccgs::io ccgs::synth nlohmann_json::nlohmann_json
  PRIVATE_DEPS ccgs::report ccgs::scene ccgs::exporters)
