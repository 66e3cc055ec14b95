# Pointmaps from depth images: the back-projection as a small library (the association benchmark and
# test link it) and the plugin module that wraps it.
ccgs_add_library(NAME pointmap_depth_core SOURCES depth_pointmap.cc PUBLIC_DEPS ccgs::core ccgs::sdk
                 PRIVATE_DEPS ccgs::plugin_common)
ccgs_add_plugin(NAME pointmap_depth SOURCES plugin.cc DEPS ccgs::pointmap_depth_core)
