# The bad-input catalogue: runs `ccgs` on every documented bad input and checks docs/BAD_INPUTS.md.
ccgs_add_test(NAME bad_input_catalogue_test SOURCES bad_input_catalogue_test.cc DEPS ccgs::synth ccgs::io)
target_compile_definitions(bad_input_catalogue_test PRIVATE CCGS_TOOL="$<TARGET_FILE:ccgs_tool>"
                                                            CCGS_CATALOGUE_DOC="${PROJECT_SOURCE_DIR}/docs/BAD_INPUTS.md"
                                                            CCGS_TEST_CRASHING_PLUGINS="${CCGS_TEST_CRASHING_PLUGINS}")
add_dependencies(bad_input_catalogue_test ccgs_tool ccgs_plugin_segmenter_maskfiles ccgs_plugin_pointmap_files
                 ccgs_plugin_segmenter_rgbd ccgs_plugin_pointmap_depth ccgs_plugin_associator_pointmap
                 ccgs_plugin_optimizer_ccgs ccgs_plugin_test_crashing ccgs_plugin_segmenter_noisy_gt
                 ccgs_plugin_optimizer_lift ccgs_plugin_pointmap_field_depth)
