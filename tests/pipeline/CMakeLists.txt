# End to end: generate a small room, run the real plugins through `ccgs run`, check the outputs.
set(e2e_plugins ccgs_plugin_segmenter_noisy_gt ccgs_plugin_pointmap_depth ccgs_plugin_associator_pointmap
                ccgs_plugin_optimizer_ccgs)
set(e2e_ready TRUE)
foreach(p ${e2e_plugins})
  if(NOT TARGET ${p})
    set(e2e_ready FALSE)
  endif()
endforeach()
if(e2e_ready)
  ccgs_add_test(NAME pipeline_end_to_end_test SOURCES pipeline_end_to_end_test.cc
                DEPS ccgs::synth ccgs::io ccgs::scene ccgs::eval ccgs::test_support nlohmann_json::nlohmann_json)
  target_compile_definitions(pipeline_end_to_end_test PRIVATE CCGS_TOOL="$<TARGET_FILE:ccgs_tool>")
  add_dependencies(pipeline_end_to_end_test ccgs_tool ${e2e_plugins})
endif()
if(e2e_ready)
  ccgs_add_test(NAME run_transaction_test SOURCES run_transaction_test.cc DEPS ccgs::synth ccgs::scene nlohmann_json::nlohmann_json)
  target_compile_definitions(run_transaction_test PRIVATE CCGS_TOOL="$<TARGET_FILE:ccgs_tool>")
  add_dependencies(run_transaction_test ccgs_tool ${e2e_plugins})
endif()

# `ccgs segment` on a field trained with the identity terms off, stripped to its 3DGS columns.
set(segment_plugins ${e2e_plugins} ccgs_plugin_optimizer_lift ccgs_plugin_pointmap_field_depth)
if(e2e_ready AND TARGET ccgs_plugin_optimizer_lift AND TARGET ccgs_plugin_pointmap_field_depth)
  ccgs_add_test(NAME segment_end_to_end_test SOURCES segment_end_to_end_test.cc
                DEPS ccgs::synth ccgs::scene ccgs::test_support nlohmann_json::nlohmann_json)
  target_compile_definitions(segment_end_to_end_test PRIVATE CCGS_TOOL="$<TARGET_FILE:ccgs_tool>")
  add_dependencies(segment_end_to_end_test ccgs_tool ${segment_plugins})
endif()
