# Pointmaps from depth images.
ccgs_add_plugin(NAME pointmap_depth SOURCES plugin.cc DEPS ccgs::association)
