# The 2D (video-style) association baseline plugin.
ccgs_add_plugin(NAME associator_video2d SOURCES plugin.cc DEPS ccgs::association)
