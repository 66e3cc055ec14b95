# Pointmaps rendered from an existing Gaussian field (expected depth, back-projected).
ccgs_add_library(NAME pointmap_field_depth_core SOURCES field_depth.cc PUBLIC_DEPS ccgs::sdk ccgs::core ccgs::render)
ccgs_add_plugin(NAME pointmap_field_depth SOURCES plugin.cc DEPS ccgs::pointmap_field_depth_core ccgs::field_file)
ccgs_add_test(NAME pointmap_field_depth_test SOURCES field_depth_test.cc DEPS ccgs::pointmap_field_depth_core)
