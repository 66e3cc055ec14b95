# The controllers: a run as one transaction (framework/run/run.h), dataset generation, the demo
# and the ablation table, called by `ccgs` and by host applications (installed as ccgs::run, with
# headers). Scoring against ground truth (eval/) is the caller's: the demo and the ablation take it
# as a callback, so no production library links the metrics.
ccgs_add_library(NAME run EXPORT_AS run SOURCES run.cc run_outputs.cc generate_dataset.cc demo.cc ablation.cc
  PUBLIC_DEPS ccgs::core ccgs::sdk ccgs::plugin ccgs::pipeline ccgs::io ccgs::synth nlohmann_json::nlohmann_json
  PRIVATE_DEPS ccgs::report ccgs::scene ccgs::exporters)

# The demo and ablation controllers through the library, with the tree's plugins.
set(controller_plugins ccgs_plugin_segmenter_noisy_gt ccgs_plugin_pointmap_depth ccgs_plugin_associator_pointmap
                       ccgs_plugin_associator_video2d ccgs_plugin_optimizer_ccgs)
ccgs_add_test(NAME run_controllers_test SOURCES controllers_test.cc DEPS ccgs::run ccgs::plugin nlohmann_json::nlohmann_json)
if(TARGET run_controllers_test)
  foreach(p ${controller_plugins})
    if(TARGET ${p})
      add_dependencies(run_controllers_test ${p})
    endif()
  endforeach()
endif()
